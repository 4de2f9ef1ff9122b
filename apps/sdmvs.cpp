// sdmvs: the command-line front end. It parses flags (cli_flags.h) into the option structs and
// calls one library entry point per subcommand (sdmvs/pipeline/commands.h).
//
// Exit codes: 0 success, 1 an error while running (the message names the file or option),
// 2 a usage error (unknown flag, bad value, bad --config line).
#include <CLI/CLI.hpp>
#include <opencv2/core/utils/logger.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_flags.h"
#include "sdmvs/core/error.h"
#include "sdmvs/dist/cluster.h"
#include "sdmvs/pipeline/commands.h"

namespace sdmvs {
namespace {

using cli::AddValue;
using cli::Flags;

constexpr const char* kExample =
    "From photos: COLMAP's structure from motion, then its image_undistorter, then sdmvs:\n"
    "  colmap image_undistorter --image_path photos --input_path sparse/0 \\\n"
    "      --output_path scene --output_type COLMAP\n"
    "  sdmvs run scene --output_path out\n"
    "out/ then holds fused.ply, cleaned.ply, mesh.ply, report.html and a COLMAP dense workspace\n"
    "(stereo/, sparse/, images/). Inputs: a COLMAP dense workspace (images/ and sparse/ with\n"
    "PINHOLE cameras, what image_undistorter writes), an MVSNet folder, a Middlebury *_par.txt.\n";

// Levenshtein distance, for "did you mean" on a mistyped flag.
size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// "unknown option '--max_imagesize': did you mean '--max_image_size'?" for the first unknown
// flag of `app`, or "" when none is close to a flag it knows (at most a quarter of the
// letters, and at least 2, differ).
std::string DidYouMean(const CLI::App* app) {
  for (std::string extra : app->remaining()) {
    if (extra.rfind("--", 0) != 0) continue;
    extra = extra.substr(0, extra.find('='));
    std::string best;
    size_t best_distance = std::string::npos;
    for (const CLI::Option* option : app->get_options()) {
      for (const std::string& name : option->get_lnames()) {
        const size_t distance = EditDistance(extra, "--" + name);
        if (distance < best_distance) {
          best_distance = distance;
          best = "--" + name;
        }
      }
    }
    if (best.empty() || best_distance > std::max<size_t>(2, extra.size() / 4)) return "";
    return "unknown option '" + extra + "': did you mean '" + best + "'?";
  }
  return "";
}

int Main(int argc, char** argv) {
  CLI::App app("sdmvs " SDMVS_VERSION
               ": multi-view stereo (PatchMatch MVS on OpenCL) from calibrated images to a "
               "fused point cloud",
               "sdmvs");
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "help for every subcommand");
  app.footer(kExample);
  cli::Settings s;
  ReconstructionOptions& r = s.reconstruction;

  CLI::App* run = app.add_subcommand(
      "run", "depth maps, fusion into fused.ply, cleanup into cleaned.ply, surface mesh.ply");
  cli::AddWorkspaceFlags(run, s, Flags{true, true, true, true});
  AddValue(run, "--clean", r.run_clean, "run: clean fused.ply into cleaned.ply (true | false)",
           "General");
  AddValue(run, "--mesh", r.run_mesh,
           "run: reconstruct mesh.ply from cleaned.ply (or fused.ply) (true | false)", "General");
  AddValue(run, "--report", r.html_report,
           "run: write report.html (settings, timings, per-view previews, renderings of the "
           "cloud) (true | false)",
           "General");
  run->footer(kExample);
  CLI::App* depth = app.add_subcommand("depth", "depth and normal maps per view (stereo/)");
  cli::AddWorkspaceFlags(depth, s, Flags{true, false});
  CLI::App* fuse = app.add_subcommand("fuse", "fuse existing depth maps into fused.ply");
  cli::AddWorkspaceFlags(fuse, s, Flags{false, true});
  CLI::App* clean = app.add_subcommand(
      "clean", "CGAL cleanup of fused.ply: outliers, grid, normals, smoothing -> cleaned.ply");
  cli::AddWorkspaceFlags(clean, s, Flags{false, false, true, false});
  cli::AddFileFlags(clean, s, "input cloud (default <workspace>/fused.ply)",
               "output cloud (default <workspace>/cleaned.ply)");
  CLI::App* mesh = app.add_subcommand(
      "mesh", "surface reconstruction (Poisson / scale-space / advancing front) -> mesh.ply");
  cli::AddWorkspaceFlags(mesh, s, Flags{false, false, false, true});
  cli::AddFileFlags(mesh, s, "input cloud (default <workspace>/cleaned.ply, else fused.ply)",
               "output mesh, .ply | .obj | .off (default <workspace>/mesh.ply)");

  EvalCommandOptions eval_settings;
  CLI::App* eval = app.add_subcommand(
      "eval", "accuracy / completeness / F1 of a cloud or mesh against a GT cloud or mesh; "
              "or depth-map error against gt/ depth maps (--depth_maps)");
  eval->add_option("reconstruction", eval_settings.reconstruction, "cloud or mesh (.ply/.obj/.off)");
  eval->add_option("gt", eval_settings.gt, "ground-truth cloud or mesh (.ply/.obj/.off)");
  eval->add_option("--tolerances", eval_settings.tolerances,
                   "scene units, comma-separated (default 0.01,0.02,0.05)");
  AddValue(eval, "--voxel_size", eval_settings.cloud.voxel_size,
           "scene units: both clouds reduced to one point per voxel first; 0 = off", "General");
  AddValue(eval, "--mesh_sample_spacing", eval_settings.cloud.mesh_sample_spacing,
           "scene units between samples of a mesh; 0 = smallest tolerance / 4", "General");
  eval->add_option("--depth_maps", eval_settings.depth_workspace,
                   "workspace: compare stereo/depth_maps/*.<kind>.bin with gt/<name>.depth.bin");
  AddValue(eval, "--kind", eval_settings.kind, "--depth_maps: geometric | photometric", "General");
  eval->add_option("--output_path", eval_settings.output_path,
                   "--depth_maps: where stereo/ is (default the workspace)");
  eval->add_option("--json", eval_settings.json,
                   "JSON result (default <reconstruction>.eval.json or <workspace>/depth_eval.json)");

  ExportCommandOptions export_settings;
  CLI::App* export_depth = app.add_subcommand(
      "export-depth", "depth / normal / cost maps as png16, pfm, npy or colour previews");
  export_depth->add_option("workspace", export_settings.workspace, "workspace folder")->required();
  AddValue(export_depth, "--formats", export_settings.formats,
           "comma-separated: png16 (value = depth * scale, see png16_scale.txt), pfm, npy, preview",
           "General");
  AddValue(export_depth, "--maps", export_settings.maps, "comma-separated: depth, normal, cost",
           "General");
  AddValue(export_depth, "--kind", export_settings.options.kind, "geometric | photometric",
           "General");
  export_depth->add_option("--output", export_settings.options.output_path,
                           "folder (default <output>/stereo/export)");
  export_depth->add_option("--output_path", export_settings.output_root,
                           "where stereo/ is (default the workspace)");
  AddValue(export_depth, "--png16_scale", export_settings.options.png16_scale,
           "png16 value per scene unit; 0 = the largest power of ten that fits every view",
           "General");
  AddValue(export_depth, "--preview_colormap", export_settings.options.preview.colormap,
           "turbo | jet | viridis | inferno | gray", "General");

  RenderCommandOptions render_settings;
  CLI::App* render = app.add_subcommand(
      "render", "draw a point cloud from one of the workspace's cameras into a PNG (CPU, no GPU)");
  render->add_option("cloud", render_settings.cloud, "point cloud (.ply), e.g. out/fused.ply")->required();
  render->add_option("--workspace", render_settings.workspace,
                     "workspace with the cameras (default: the cloud's folder)");
  for (const char* name : {"input_format", "image_path", "sparse_path"}) {
    VisitWorkspaceOptions(render_settings.workspace_options,
                          [&](const char* field, auto& value, const char* text) {
                            if (std::string(field) == name) {
                              AddValue(render, std::string("--") + field, value, text, "General");
                            }
                          });
  }
  AddValue(render, "--view", render_settings.view, "the camera: view index or image name", "General");
  render->add_option("--output", render_settings.output,
                     "PNG file (default <cloud without .ply>.<view>.png)");
  AddValue(render, "--width", render_settings.width, "pixels", "General");
  AddValue(render, "--height", render_settings.height,
           "pixels; 0 = the width times the camera's aspect ratio", "General");
  AddValue(render, "--fit", render_settings.fit,
           "zoom onto the cloud from the camera's position (true | false)", "General");
  AddValue(render, "--margin", render_settings.margin, "--fit: frame fraction left free per side",
           "General");
  AddValue(render, "--roll", render_settings.roll,
           "degrees the camera is turned about its viewing axis (with --fit; e.g. 90 or -90 for "
           "photos taken with the camera on its side)",
           "General");
  AddValue(render, "--point_size", render_settings.splat.point_size,
           "pixels per point side; 0 = from the point spacing and depth", "General");
  std::string background = "40,40,40";
  AddValue(render, "--background", background, "white | black | r,g,b (0..255 each)", "General");
  render->footer("Example: sdmvs render out/fused.ply --workspace scene --view 3 --fit true "
                 "--output view3.png\n");

  CLI::App* devices = app.add_subcommand("devices", "list the OpenCL devices (--device ids)");
  devices->add_flag("--check", s.check_devices, "build and run a small kernel on each device");
  devices->add_flag("--peak", s.peak_devices, "measure each device's fp32 multiply-add rate (GFLOP/s)");
  CLI::App* version = app.add_subcommand("version", "print the version");
  CLI::App* help = app.add_subcommand("help", "help for sdmvs or for one subcommand");
  help->add_option("subcommand", s.help_topic,
                   "run | depth | fuse | clean | mesh | eval | export-depth | render | devices | version");

  if (argc > 1 && argv[1][0] != '-') {
    const std::string name = argv[1];
    bool known = false;
    for (const char* sub : {"run", "depth", "fuse", "clean", "mesh", "eval", "export-depth",
                            "render", "devices", "version", "help"}) {
      known = known || name == sub;
    }
    if (!known) {
      std::cerr << "error: unknown subcommand '" << name
                << "': allowed values are run, depth, fuse, clean, mesh, eval, "
                   "export-depth, render, devices, version, help\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::string where = "sdmvs";
    const CLI::App* innermost = &app;
    for (CLI::App* sub : app.get_subcommands()) {
      where += " " + sub->get_name();
      innermost = sub;
    }
    std::string message = e.what();
    if (dynamic_cast<const CLI::ExtrasError*>(&e) != nullptr) {
      const std::string suggestion = DidYouMean(innermost);
      if (!suggestion.empty()) message = suggestion;
    }
    if (LaunchedRank() == 0) {
      std::cerr << "error: " << message << " (see '" << where << " --help')\n";
    }
    return 2;
  }

  if (*version) {
    std::cout << "sdmvs " << SDMVS_VERSION << "\n";
    return 0;
  }
  if (*help) {
    if (s.help_topic.empty()) {
      // Not app.help(): after parsing it delegates to the selected subcommand, i.e. `help`.
      std::cout << app.get_formatter()->make_help(&app, "sdmvs", CLI::AppFormatMode::Normal);
      return 0;
    }
    try {
      // Prefixed, so that the usage line reads "sdmvs run [OPTIONS] ..." as typed.
      std::cout << app.get_subcommand(s.help_topic)->help("sdmvs");
    } catch (const CLI::OptionNotFound&) {
      std::cerr << "error: no subcommand '" << s.help_topic
                << "': allowed values are run, depth, fuse, clean, mesh, eval, "
                   "export-depth, render, devices, version, help\n";
      return 2;
    }
    return 0;
  }
  if (*render) {
    RequireOneProcess("render");
    if (background == "white") {
      render_settings.splat.background = {255, 255, 255};
    } else if (background == "black") {
      render_settings.splat.background = {0, 0, 0};
    } else {
      std::vector<std::string> parts;
      std::stringstream list(background);
      for (std::string part; std::getline(list, part, ',');) parts.push_back(part);
      bool ok = parts.size() == 3;
      for (size_t c = 0; ok && c < 3; ++c) {
        size_t used = 0;
        int value = -1;
        try {
          value = std::stoi(parts[c], &used);
        } catch (const std::exception&) {
          used = 0;
        }
        ok = used == parts[c].size() && value >= 0 && value <= 255;
        if (ok) render_settings.splat.background[c] = static_cast<uint8_t>(value);
      }
      if (!ok) {
        throw UsageError("--background '" + background + "': expected white, black or r,g,b "
                         "with each in 0..255");
      }
    }
    return RunRenderCommand(render_settings);
  }
  if (*devices) return RunDevicesCommand(s.check_devices, s.peak_devices);
  if (*eval) {
    RequireOneProcess("eval");
    return RunEvalCommand(eval_settings);
  }
  if (*export_depth) {
    RequireOneProcess("export-depth");
    return RunExportCommand(export_settings);
  }

  CLI::App* active = *run ? run : (*depth ? depth : (*clean ? clean : (*mesh ? mesh : fuse)));
  cli::ConfigOrigins origins;
  if (!s.config_path.empty()) origins = cli::ApplyConfig(active, s.config_path);
  if (active == run || active == depth) cli::ApplyMethodAndPreset(active, r.method, r.preset, &origins);
  ParseViewRange(r.views, &r.stage);
  r.stage.quiet = r.quiet;
  r.fusion.max_image_size = r.workspace_options.max_image_size;
  // Without geometric passes only photometric maps exist; fuse those unless told otherwise.
  if (!r.patch_match.LastPassIsGeometric() && active != fuse) {
    CLI::Option* input_type = active->get_option_no_throw("--Fusion.input_type");
    if (input_type != nullptr && input_type->count() == 0) r.fusion.input_type = "photometric";
  }
  try {
    r.workspace_options.Check();
    if (active == run || active == depth) {
      r.patch_match.Check();
      r.stage.Check();
    }
    if (active == run || active == fuse) r.fusion.Check();
    if (active == run || active == clean) r.cleanup.Check();
    if (active == run || active == mesh) r.mesh.Check();
  } catch (const UsageError&) {
    throw;
  } catch (const Error& e) {
    cli::RethrowWithOrigin(e, origins);
  }

  if (active == clean || active == mesh) {
    RequireOneProcess(active->get_name());
    return active == clean ? RunCleanCommand(r) : RunMeshCommand(r);
  }
  try {
    s.cluster.Check();
  } catch (const Error& e) {
    cli::RethrowWithOrigin(e, origins);
  }
  const std::vector<std::string> args(argv, argv + argc);
  return RunOnCluster(s.mpi, s.cluster, &r, [&](Cluster& cluster) {
    if (active == run) return RunPipeline(r, args, cluster);
    if (active == depth) return RunDepthCommand(r, cluster);
    return RunFuseCommand(r, cluster);
  });
}

}  // namespace
}  // namespace sdmvs

int main(int argc, char** argv) {
  // Every problem reaches the user as our one-line error; OpenCV's own log lines would only
  // repeat it (or confuse it).
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  // Line-buffered even into a file or a pipe (std::cout writes through stdout): a log or a
  // watching program sees each line when it is printed, not when a 4 KiB buffer fills or the
  // run ends.
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  try {
    return sdmvs::Main(argc, argv);
  } catch (const sdmvs::UsageError& e) {
    std::cout << std::flush;
    // Every rank of a launch parses the same command line: one line is enough.
    if (sdmvs::LaunchedRank() == 0) std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cout << std::flush;
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  } catch (...) {
    std::cout << std::flush;
    std::cerr << "error: unknown exception\n";
    return 1;
  }
}
