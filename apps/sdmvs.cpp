// sdmvs: the command-line front end. It only parses options and calls one library entry point
// per stage (LoadWorkspace, RunDepthStage, RunFusion, RunCleanup, RunMeshing, RunCloudEval,
// EvaluateDepthMaps, RunExportDepth); everything else lives in libsdmvs.
//
// Exit codes: 0 success, 1 an error while running (the message names the file or option),
// 2 a usage error (unknown flag, bad value, bad --config line).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "sdmvs/cl/devices.h"
#include "sdmvs/core/error.h"
#include "sdmvs/dist/cluster.h"
#include "sdmvs/eval/cloud_eval.h"
#include "sdmvs/eval/depth_eval.h"
#include "sdmvs/geometry/point_cleanup.h"
#include "sdmvs/geometry/surface.h"
#include "sdmvs/io/depth_export.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth_stage.h"
#include "sdmvs/mvs/fusion.h"
#include "sdmvs/mvs/patch_match_options.h"
#include "sdmvs/mvs/full_method.h"
#include "sdmvs/mvs/preset_options.h"
#include "sdmvs/util/atomic_file.h"
#include "sdmvs/util/byte_size.h"
#include "sdmvs/util/ini_file.h"

namespace sdmvs {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string Seconds(double seconds) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.2f s", seconds);
  return text;
}

// JSON value of an option field; floats go through their shortest decimal form so that 0.2f
// reads 0.2 in the report, not 0.20000000298023224.
template <typename T>
nlohmann::json JsonValue(const T& value) {
  if constexpr (std::is_same_v<T, float>) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.7g", value);
    return std::stod(text);
  } else {
    return value;
  }
}

// A usage error: reported like a CLI parse error (exit code 2).
class UsageError : public Error {
 public:
  using Error::Error;
};

// ---- option tables: one list per options struct, used for the flags, the --config keys and
// the run report, so the three can never disagree ----------------------------------------------

template <typename Visitor>
void VisitWorkspaceOptions(WorkspaceOptions& o, Visitor&& visit) {
  visit("input_format", o.input_format, "auto | colmap | mvsnet | middlebury");
  visit("image_path", o.image_path, "images folder (default <workspace>/images)");
  visit("sparse_path", o.sparse_path,
        "sparse model folder (default <workspace>/sparse or sparse/0); middlebury: the *_par.txt");
  visit("output_path", o.output_path, "where stereo/ and fused.ply go (default: the workspace)");
  visit("max_image_size", o.max_image_size, "pixels, longest image side; 0 = full resolution");
  visit("max_src_images", o.max_src_images, "source views per reference view, 1..32");
  visit("min_triangulation_angle", o.min_triangulation_angle,
        "degrees: shared sparse points below it do not count for view selection");
  visit("depth_min", o.depth_min, "scene units; 0 = from sparse points / cams");
  visit("depth_max", o.depth_max, "scene units; 0 = from sparse points / cams");
  visit("bbox", o.bbox,
        "region of interest xmin,ymin,zmin,xmax,ymax,zmax: depth ranges from its corners, fused "
        "points outside it dropped");
  visit("roi", o.roi,
        "without --bbox: sparse (fusion keeps points inside the sparse points' box, outermost "
        "0.5 % per axis cut, grown by --roi_margin per side) | none (keep every fused point)");
  visit("roi_margin", o.roi_margin, "--roi sparse: growth per side, fraction of the box's extent");
  visit("support_plane", o.support_plane,
        "with a region of interest: auto (fusion removes the plane the object stands on when the "
        "cameras surround it) | remove (for any capture) | keep");
}

template <typename Visitor>
void VisitFusionOptions(FusionOptions& o, Visitor&& visit) {
  visit("min_consistent", o.min_consistent, "source views that must agree with the reference");
  visit("max_reproj_error", o.max_reproj_error, "pixels, forward-backward reprojection error");
  visit("max_depth_diff", o.max_depth_diff, "relative depth difference");
  visit("max_normal_error", o.max_normal_error, "degrees between normals");
  visit("input_type", o.input_type, "which maps to fuse: geometric | photometric");
  visit("max_image_size", o.max_image_size, "informational; the maps carry their own size");
}

template <typename Options, typename Visit>
nlohmann::json ToJson(Options options, Visit visit_fields) {
  nlohmann::json json = nlohmann::json::object();
  visit_fields(options, [&](const char* name, const auto& value, const char*) {
    json[name] = JsonValue(value);
  });
  return json;
}

// ---- settings of one invocation -------------------------------------------------------------

struct Settings {
  std::string workspace;
  WorkspaceOptions workspace_options;
  PatchMatchOptions patch_match;
  FusionOptions fusion;
  DepthStageOptions stage;
  CleanupOptions cleanup;
  MeshOptions mesh;
  bool run_clean = true;    // run: clean fused.ply into cleaned.ply
  bool run_mesh = true;     // run: mesh the (cleaned) cloud into mesh.ply
  std::string input_path;   // clean / mesh: --input (default in the workspace)
  std::string output_file;  // clean / mesh: --output (default in the workspace)
  std::string views;        // --views i:j
  std::string config_path;  // --config
  std::string preset = "default";  // --preset: fast | default | high (run, depth)
  std::string method = "acmmp";    // --method: acmmp | sdmvs (run, depth)
  bool quiet = false;
  bool mpi = false;         // --mpi: spread the work over the ranks of an MPI job
  ClusterOptions cluster;   // --mpi_timeout
  bool check_devices = false;
  bool peak_devices = false;
  std::string help_topic;
  DeviceInfo device;  // run / depth: the device the banner names
};

// Which flags a subcommand takes.
struct Flags {
  bool depth = false;   // device, PatchMatch, views, seed
  bool fusion = false;  // Fusion
  bool cleanup = false; // Cleanup
  bool mesh = false;    // Mesh
};

template <typename T>
CLI::Option* AddValue(CLI::App* app, const std::string& name, T& value, const std::string& help,
                      const std::string& group) {
  CLI::Option* option = app->add_option(name, value, help)->group(group);
  if constexpr (std::is_same_v<T, bool>) {
    option->default_str(value ? "true" : "false");
  } else {
    option->capture_default_str();
  }
  return option;
}

void AddWorkspaceFlags(CLI::App* app, Settings& s, Flags flags) {
  app->add_option("workspace", s.workspace,
                  "workspace folder (COLMAP dense workspace, MVSNet folder, or Middlebury)")
      ->required();
  const std::string general = "General";
  VisitWorkspaceOptions(s.workspace_options, [&](const char* name, auto& value, const char* help) {
    AddValue(app, std::string("--") + name, value, help, general);
  });
  app->add_flag("--overwrite", s.stage.overwrite, "recompute outputs that already exist")
      ->group(general);
  app->add_flag("--quiet", s.quiet, "no banner, no per-view lines")->group(general);
  app->add_option("--config", s.config_path,
                  "INI file with [general], [PatchMatch], [Fusion] sections; flags given on "
                  "the command line win")
      ->group(general);
  if (flags.depth || flags.fusion) {
    app->add_flag("--mpi", s.mpi,
                  "spread the views over the ranks of an MPI job (automatic under mpirun / srun)")
        ->group(general);
    AddValue(app, "--mpi_timeout", s.cluster.timeout_seconds,
             "seconds a busy rank may stay silent before the MPI job is ended", general);
  }
  if (flags.depth) {
    app->add_option("--method", s.method,
                    "acmmp (the ACMMP-class baseline, the --PatchMatch defaults) | sdmvs (every "
                    "SD-MVS part: deformed patches and propagation, propagation over 3 scales "
                    "(the cost at 1, see README), spherical refinement, EM; see README \"Methods\"); flags given "
                    "explicitly win, and the method's values win over the preset's")
        ->group(general)
        ->capture_default_str();
    app->add_option("--preset", s.preset,
                    "speed/quality preset: fast | default | high; sets --max_image_size, "
                    "--max_src_images, --PatchMatch.cost_scales, num_iterations, num_geom_passes, "
                    "num_geom_iterations, photometric_scale, --Fusion.max_normal_error (see README "
                    "\"Presets\"); flags given "
                    "explicitly win")
        ->group(general)
        ->capture_default_str();
    VisitDepthStageOptions(s.stage, [&](const char* name, auto& value, const char* help) {
      AddValue(app, std::string("--") + name, value, help, general);
    });
    app->add_option("--views", s.views,
                    "i:j computes only views i..j-1 (sharding across machines); default all")
        ->group(general);
    CLI::Option* seed =
        app->add_option("--seed", s.patch_match.seed, "shortcut for --PatchMatch.seed")
            ->group(general);
    AddValue(app, "--segmentation", s.stage.segmentation.method,
             "instance masks for --PatchMatch.cost_patch/propagation deformed: auto (masks/ when "
             "every view has one, else graph) | sam (masks/ required) | graph | slic | none",
             general);
    VisitSegmentationOptions(s.stage.segmentation, [&](const char* name, auto& value, const char* help) {
      AddValue(app, std::string("--Segmentation.") + name, value, help, "Segmentation");
    });
    VisitPatchMatchOptions(s.patch_match, [&](const char* name, auto& value, const char* help) {
      CLI::Option* option =
          AddValue(app, std::string("--PatchMatch.") + name, value, help, "PatchMatch");
      if (std::string(name) == "seed") option->excludes(seed);
    });
  }
  if (flags.fusion) {
    VisitFusionOptions(s.fusion, [&](const char* name, auto& value, const char* help) {
      AddValue(app, std::string("--Fusion.") + name, value, help, "Fusion");
    });
  }
  if (flags.cleanup) {
    VisitCleanupOptions(s.cleanup, [&](const char* name, auto& value, const char* help) {
      AddValue(app, std::string("--Cleanup.") + name, value, help, "Cleanup");
    });
  }
  if (flags.mesh) {
    VisitMeshOptions(s.mesh, [&](const char* name, auto& value, const char* help) {
      AddValue(app, std::string("--Mesh.") + name, value, help, "Mesh");
    });
  }
}

// clean / mesh: one input and one output file, defaults inside the workspace.
void AddFileFlags(CLI::App* app, Settings& s, const std::string& input_help,
                  const std::string& output_help) {
  app->add_option("--input", s.input_path, input_help)->group("General");
  app->add_option("--output", s.output_file, output_help)->group("General");
}

// ---- --config ---------------------------------------------------------------------------------

// Where each option set from the config file came from, for error messages.
using ConfigOrigins = std::map<std::string, std::string>;  // "--PatchMatch.refine" -> "f.ini:3"

// Flag spelling of an INI entry, or "" for an unknown section.
std::string FlagForEntry(const IniEntry& entry) {
  if (entry.section.empty() || entry.section == "general") {
    return "--" + entry.key;  // dotted keys ("PatchMatch.refine") work here too
  }
  if (entry.section == "PatchMatch" || entry.section == "Fusion" || entry.section == "Cleanup" ||
      entry.section == "Mesh" || entry.section == "Segmentation") {
    return "--" + entry.section + "." + entry.key;
  }
  return "";
}

// Every flag any reconstruction subcommand knows, so that one config file can serve run, depth
// and fuse: keys of another subcommand are skipped, unknown keys are errors.
std::set<std::string> AllKnownFlags() {
  CLI::App scratch;
  Settings s;
  AddWorkspaceFlags(&scratch, s, Flags{true, true, true, true});
  AddFileFlags(&scratch, s, "", "");
  AddValue(&scratch, "--clean", s.run_clean, "", "General");
  AddValue(&scratch, "--mesh", s.run_mesh, "", "General");
  std::set<std::string> names;
  for (const CLI::Option* option : scratch.get_options()) {
    for (const std::string& name : option->get_lnames()) names.insert("--" + name);
  }
  return names;
}

ConfigOrigins ApplyConfig(CLI::App* app, const std::string& path) {
  ConfigOrigins origins;
  const std::vector<IniEntry> entries = [&] {
    try {
      return ReadIniFile(path);
    } catch (const Error& e) {
      throw UsageError(e.what());
    }
  }();
  const std::set<std::string> known = AllKnownFlags();
  for (const IniEntry& entry : entries) {
    const std::string where = path + ":" + std::to_string(entry.line);
    const std::string flag = FlagForEntry(entry);
    if (flag.empty()) {
      throw UsageError(where + ": unknown section [" + entry.section +
                       "]: allowed sections are general, PatchMatch, Fusion, Cleanup, Mesh, Segmentation");
    }
    if (flag == "--config" || flag == "--help") {
      throw UsageError(where + ": '" + entry.key + "' cannot be set from a config file");
    }
    CLI::Option* option = app->get_option_no_throw(flag);
    if (option == nullptr) {
      if (known.count(flag)) continue;  // meant for another subcommand
      const std::string section = entry.section.empty() ? "general" : entry.section;
      throw UsageError(where + ": unknown option '" + entry.key + "' in [" + section +
                       "] (see 'sdmvs " + app->get_name() + " --help')");
    }
    if (option->count() > 0 && origins.count(flag) == 0) continue;  // command line wins
    try {
      option->clear();
      if (option->get_expected_min() == 0) {
        // A flag (--overwrite, --quiet): the value says whether it is set.
        bool on = false;
        if (!CLI::detail::lexical_cast(entry.value, on)) {
          throw UsageError(where + ": " + flag + " '" + entry.value + "': expected true or false");
        }
        if (!on) continue;
        option->add_result("true");
      } else {
        option->add_result(entry.value);
      }
      option->run_callback();
    } catch (const CLI::Error& e) {
      throw UsageError(where + ": " + e.what());
    }
    origins[flag] = where;
  }
  return origins;
}

// Sets the flags that neither the command line, nor --config, nor an earlier call set, and
// records `origin` for each, so that a check error on one names where its value came from.
void SetUnsetFlags(CLI::App* app, const std::vector<std::pair<std::string, std::string>>& flags,
                   const std::string& origin, ConfigOrigins* origins) {
  for (const auto& [flag, value] : flags) {
    CLI::Option* option = app->get_option_no_throw(flag);
    if (option == nullptr || option->count() > 0) continue;
    option->add_result(value);
    option->run_callback();
    (*origins)[flag] = origin;
  }
}

// The method first, then the preset: an explicit flag beats both, and the method's switches
// (e.g. sdmvs's 2 cost scales) beat the preset's speed settings.
void ApplyMethodAndPreset(CLI::App* app, const std::string& method, const std::string& preset,
                          ConfigOrigins* origins) {
  try {
    SetUnsetFlags(app, MethodFlags(method), "--method " + method, origins);
    SetUnsetFlags(app, PresetNamed(preset).Flags(), "--preset " + preset, origins);
  } catch (const Error& e) {
    throw UsageError(e.what());
  }
}

// Re-throws an option-check error with the config line that set the option, if one did.
[[noreturn]] void RethrowWithOrigin(const Error& e, const ConfigOrigins& origins) {
  const std::string message = e.what();
  const std::string flag = message.substr(0, message.find_first_of(" :"));
  const auto it = origins.find(flag);
  if (it != origins.end()) throw UsageError(it->second + ": " + message);
  throw UsageError(message);
}

// ---- the stages -------------------------------------------------------------------------------

void ParseViews(const std::string& text, DepthStageOptions* stage) {
  if (text.empty()) return;
  const std::string usage =
      "--views '" + text + "': expected i:j (first view, one past the last), e.g. 0:10";
  const size_t colon = text.find(':');
  if (colon == std::string::npos) throw UsageError(usage);
  const std::string first = text.substr(0, colon), last = text.substr(colon + 1);
  auto parse = [&](const std::string& part, int fallback) {
    if (part.empty()) return fallback;
    size_t used = 0;
    int value = 0;
    try {
      value = std::stoi(part, &used);
    } catch (const std::exception&) {
      throw UsageError(usage);
    }
    if (used != part.size() || value < 0) throw UsageError(usage);
    return value;
  };
  stage->view_begin = parse(first, 0);
  stage->view_end = parse(last, -1);
  if (stage->view_end != -1 && stage->view_end <= stage->view_begin) {
    throw UsageError("--views '" + text + "': the range is empty (j must be greater than i)");
  }
}

void CheckViewRange(const DepthStageOptions& stage, size_t num_views) {
  const int n = static_cast<int>(num_views);
  if (stage.view_begin >= n || stage.view_end > n) {
    throw UsageError("--views " + std::to_string(stage.view_begin) + ":" +
                     (stage.view_end < 0 ? std::string() : std::to_string(stage.view_end)) +
                     ": the workspace has " + std::to_string(n) + " views (0:" +
                     std::to_string(n) + ")");
  }
}

bool CoversAllViews(const DepthStageOptions& stage, size_t num_views) {
  return stage.view_begin == 0 &&
         (stage.view_end < 0 || stage.view_end >= static_cast<int>(num_views));
}

void PrintBanner(Settings& s, bool depth, bool fusion, const Cluster& cluster,
                 std::string* device_line) {
  if (depth) {
    const std::string spec = DeviceSpecForRank(s.stage.device, cluster.local_rank());
    s.device = SelectDepthDevice(spec);
    *device_line = IsReferenceDevice(spec) ? DescribeDepthDevice(spec) : s.device.Describe();
  }
  if (s.quiet) return;
  std::cout << "sdmvs " << SDMVS_VERSION << "\n";
  if (depth) std::cout << "device: " << *device_line << "\n";
  if (cluster.size() > 1) {
    std::cout << "MPI: " << cluster.size() << " ranks (rank 0 on " << cluster.host()
              << "; the report lists every rank's device)\n";
  }
  // The options as INI sections, so that the banner can be pasted into a --config file.
  std::cout << "[general]\n";
  if (depth) std::cout << "  method = " << s.method << "\n  preset = " << s.preset << "\n";
  if (depth) s.stage.Print();
  WorkspaceOptions workspace_options = s.workspace_options;
  VisitWorkspaceOptions(workspace_options, [](const char* name, const auto& value, const char*) {
    std::cout << "  " << name << " = " << value << "\n";
  });
  if (depth) s.patch_match.Print();
  if (fusion) s.fusion.Print();
  std::cout << std::flush;
}

// The output root without loading the model: --output_path or the workspace.
std::string OutputRoot(const Settings& s) {
  return s.workspace_options.output_path.empty() ? s.workspace : s.workspace_options.output_path;
}

std::string InRoot(const std::string& root, const char* name) {
  return (std::filesystem::path(root) / name).string();
}

// Resume: true when `output` exists and is not older than `input`.
bool UpToDate(const std::string& output, const std::string& input) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(output, ec)) return false;
  const auto out_time = std::filesystem::last_write_time(output, ec);
  if (ec) return false;
  const auto in_time = std::filesystem::last_write_time(input, ec);
  return !ec && out_time >= in_time;
}

nlohmann::json CleanupJson(const CleanupReport& report) {
  nlohmann::json steps = nlohmann::json::array();
  for (const CleanupStep& step : report.steps) {
    steps.push_back({{"name", step.name}, {"ran", step.ran}, {"points_in", step.points_in},
                     {"points_out", step.points_out}, {"seconds", step.seconds},
                     {"note", step.note}});
  }
  return {{"points_in", report.points_in}, {"points_out", report.points_out},
          {"seconds", report.seconds}, {"steps", steps}};
}

nlohmann::json MeshJson(const MeshReport& report) {
  return {{"method", report.method}, {"input_points", report.input_points},
          {"average_spacing", report.average_spacing},
          {"faces_before_trim", report.faces_before_trim}, {"vertices", report.vertices},
          {"faces", report.faces}, {"reconstruct_seconds", report.reconstruct_seconds},
          {"seconds", report.seconds}, {"path", report.path}};
}

// Where fusion crops, for the banner: the box, and where it came from.
std::string DescribeRoi(const Workspace& workspace, const WorkspaceOptions& options) {
  if (!workspace.has_roi) {
    return options.roi == "none" ? std::string("none (--roi none: fused points are not cropped)")
                                 : "none (fused points are not cropped: " +
                                       std::to_string(workspace.roi_points) +
                                       " sparse points are too few for --roi sparse)";
  }
  std::ostringstream out;
  out << std::setprecision(6) << "fused points kept inside " << workspace.roi_min.x() << ","
      << workspace.roi_min.y() << "," << workspace.roi_min.z() << "," << workspace.roi_max.x()
      << "," << workspace.roi_max.y() << "," << workspace.roi_max.z();
  if (workspace.roi_source == "sparse") {
    out << " (from " << workspace.roi_points << " sparse points; --roi none keeps all)";
  } else {
    out << " (--bbox)";
  }
  return out.str();
}

Workspace LoadAndDescribe(const Settings& s) {
  const auto start = Clock::now();
  Workspace workspace = LoadWorkspace(s.workspace, s.workspace_options);
  if (!s.quiet) {
    std::cout << "workspace: " << workspace.root << " (" << workspace.format << ", "
              << workspace.model.views.size() << " views, " << workspace.model.points.size()
              << " sparse points), loaded in " << Seconds(SecondsSince(start)) << "\n"
              << "output: " << workspace.output_root << "\n"
              << "roi: " << DescribeRoi(workspace, s.workspace_options) << "\n"
              << std::flush;
  }
  return workspace;
}

// Flushed: whoever watches the log (or a test) knows that fusion starts now.
void PrintDepthReport(const DepthStageReport& report) {
  std::cout << "depth: " << report.views_computed << " view passes computed, "
            << report.views_skipped << " skipped (outputs exist) in " << Seconds(report.seconds);
  if (report.ranks > 1) std::cout << " on " << report.ranks << " ranks";
  std::cout << std::endl;  // flushed: a log watcher knows the depth stage is over
}

// The memory estimate, after the workspace is loaded and before any work (part of the banner).
void PrintMemoryEstimate(const Settings& s, const Workspace& workspace, bool depth, bool fusion) {
  if (s.quiet) return;
  if (depth && s.patch_match.photometric_scale == "auto") {
    std::cout << "schedule: --PatchMatch.photometric_scale auto = "
              << ResolvePhotometricScale(workspace.model, s.patch_match).photometric_scale
              << " (2 when the largest working image has >= 1 megapixel and num_geom_passes >= 2)\n";
  }
  if (depth) {
    const DepthStageMemory memory =
        EstimateDepthStageMemory(workspace, s.patch_match, s.stage, s.stage.DeviceBudget(s.device));
    std::cout << "memory: " << memory.Describe();
    if (memory.passes > 0) {
      std::cout << "; device limit " << FormatBytes(s.stage.DeviceMemoryLimit(s.device))
                << (s.stage.max_device_memory == "auto"
                        ? std::string(" (its global memory; see --max_device_memory)")
                        : " (--max_device_memory " + s.stage.max_device_memory + ")");
    }
    std::cout << "\n";
  }
  if (fusion) {
    std::cout << "memory: fusion host up to "
              << FormatBytes(EstimateFusionHostBytes(workspace, s.fusion)) << "\n";
  }
  std::cout << std::flush;
}

// Fusion across the ranks when there are several (same bytes), else the one-pass path, which
// is faster in one process (no candidate files).
FusionReport Fuse(const Workspace& workspace, const Settings& s, Cluster& cluster) {
  return cluster.size() > 1 ? RunFusion(workspace, s.fusion, s.stage.overwrite, cluster)
                            : RunFusion(workspace, s.fusion, s.stage.overwrite);
}

void PrintFusionReport(const FusionReport& report) {
  if (report.support_plane_tested) {
    const SupportPlane& sp = report.support_plane;
    std::ostringstream line;
    line << std::setprecision(4);
    if (sp.removed) {
      line << "support plane: removed " << sp.removed_points << " points on or under the plane ("
           << sp.normal.x() << "," << sp.normal.y() << "," << sp.normal.z() << ") . X = " << sp.offset
           << " (up to " << sp.distance << " above it, " << sp.removal_distance
           << " under the object; --support_plane keep keeps them)";
    } else {
      line << "support plane: none removed (" << sp.reason << ")";
    }
    std::cout << line.str() << "\n";
  }
  std::cout << "fused.ply: " << report.path << " (" << report.num_points << " points";
  if (report.seconds > 0) std::cout << ", fused in " << Seconds(report.seconds);
  std::cout << ")\n";
}

nlohmann::json SupportPlaneJson(const SupportPlane& sp) {
  nlohmann::json j = {{"object_centric", sp.object_centric}, {"found", sp.found},
                      {"removed", sp.removed}, {"distance", sp.distance},
                      {"removal_distance", sp.removal_distance}};
  if (sp.found) {
    j["normal"] = {sp.normal.x(), sp.normal.y(), sp.normal.z()};
    j["offset"] = sp.offset;
    j["inliers"] = sp.inliers;
  }
  if (sp.removed) j["removed_points"] = sp.removed_points;
  else j["reason"] = sp.reason;
  return j;
}

// The banner, the workspace and the --views check, on every rank: they fail alike everywhere
// (a missing file, a bad option), and then the job ends with one message.
Workspace Prepare(Settings& s, Cluster& cluster, bool depth, bool fusion) {
  Workspace workspace;
  RunOnEveryRank(cluster, [&] {
    std::string device;
    PrintBanner(s, depth, fusion, cluster, &device);
    workspace = LoadAndDescribe(s);
    if (depth) CheckViewRange(s.stage, workspace.model.views.size());
    const size_t n = workspace.model.views.size();
    PrintMemoryEstimate(s, workspace, depth, fusion && (!depth || CoversAllViews(s.stage, n)));
  });
  return workspace;
}

int RunDepth(Settings& s, Cluster& cluster) {
  const Workspace workspace = Prepare(s, cluster, true, false);
  const DepthStageReport report = RunDepthStage(workspace, s.patch_match, s.stage, cluster);
  if (cluster.IsRoot()) PrintDepthReport(report);
  return 0;
}

int RunFuse(Settings& s, Cluster& cluster) {
  const Workspace workspace = Prepare(s, cluster, false, true);
  const FusionReport report = Fuse(workspace, s, cluster);
  if (cluster.IsRoot()) PrintFusionReport(report);
  return 0;
}

int RunClean(Settings& s) {
  if (!s.quiet) s.cleanup.Print();
  const std::string root = OutputRoot(s);
  RunCleanup(s.input_path.empty() ? InRoot(root, "fused.ply") : s.input_path,
             s.output_file.empty() ? InRoot(root, "cleaned.ply") : s.output_file, s.cleanup);
  return 0;
}

// Default mesh input: cleaned.ply when `sdmvs clean` made one, else fused.ply.
std::string DefaultMeshInput(const std::string& root) {
  const std::string cleaned = InRoot(root, "cleaned.ply");
  return std::filesystem::is_regular_file(cleaned) ? cleaned : InRoot(root, "fused.ply");
}

int RunMesh(Settings& s) {
  if (!s.quiet) s.mesh.Print();
  const std::string root = OutputRoot(s);
  RunMeshing(s.input_path.empty() ? DefaultMeshInput(root) : s.input_path,
             s.output_file.empty() ? InRoot(root, "mesh.ply") : s.output_file, s.mesh);
  return 0;
}

struct EvalSettings {
  std::string reconstruction;   // cloud or mesh file
  std::string gt;               // cloud or mesh file
  std::string tolerances;       // a,b,c
  CloudEvalOptions cloud;
  std::string depth_workspace;  // --depth_maps: evaluate depth maps against <ws>/gt/
  std::string kind = "geometric";
  std::string output_path;      // where stereo/ is for --depth_maps (default the workspace)
  std::string json;             // --json
};

std::vector<double> ParseTolerances(const std::string& text) {
  std::vector<double> values;
  std::stringstream list(text);
  std::string item;
  while (std::getline(list, item, ',')) {
    size_t used = 0;
    double value = 0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) {
      throw UsageError("--tolerances '" + text + "': expected comma-separated numbers, e.g. 0.0005,0.001,0.002");
    }
    values.push_back(value);
  }
  return values;
}

int RunEval(EvalSettings& e) {
  if (!e.depth_workspace.empty()) {
    if (!e.reconstruction.empty()) {
      throw UsageError("sdmvs eval: give either <cloud> <gt> or --depth_maps <workspace>, not both");
    }
    const std::vector<DepthEvalResult> results =
        EvaluateDepthMaps(e.depth_workspace, e.kind, e.output_path);
    PrintDepthEval(results);
    const std::string json =
        e.json.empty() ? InRoot(e.output_path.empty() ? e.depth_workspace : e.output_path,
                                "depth_eval.json")
                       : e.json;
    const std::string text = DepthEvalToJson(results) + "\n";
    WriteFileAtomically(json, [&](std::ostream& out) { out << text; });
    std::cout << "Wrote " << json << "\n";
    return 0;
  }
  if (e.reconstruction.empty() || e.gt.empty()) {
    throw UsageError("sdmvs eval: expected <cloud.ply> <gt.ply> --tolerances a,b,c, or "
                     "--depth_maps <workspace> (see 'sdmvs eval --help')");
  }
  if (!e.tolerances.empty()) e.cloud.tolerances = ParseTolerances(e.tolerances);
  std::string json = e.json;
  if (json.empty()) {
    json = (std::filesystem::path(e.reconstruction).replace_extension("").string()) + ".eval.json";
  }
  RunCloudEval(e.reconstruction, e.gt, e.cloud, json);
  return 0;
}

struct ExportSettings {
  std::string workspace;
  ExportDepthOptions options;
  std::string formats = "png16";
  std::string maps = "depth";
  std::string output_root;  // --output_path: where stereo/ is
};

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream list(text);
  std::string item;
  while (std::getline(list, item, ',')) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

int RunExport(ExportSettings& e) {
  e.options.formats = SplitList(e.formats);
  e.options.maps = SplitList(e.maps);
  RunExportDepth(e.workspace, e.options, e.output_root);
  return 0;
}

int FinishRun(Settings& s, const std::vector<std::string>& argv, const Workspace& workspace,
              const DepthStageReport& depth, const FusionReport* fused, double load_seconds,
              Clock::time_point start);

int RunAll(Settings& s, const std::vector<std::string>& argv, Cluster& cluster) {
  const auto start = Clock::now();
  const Workspace workspace = Prepare(s, cluster, true, true);
  const double load_seconds = SecondsSince(start);

  const DepthStageReport depth = RunDepthStage(workspace, s.patch_match, s.stage, cluster);
  // Printed (and flushed) before fusion starts, so a log watcher knows which stage is running.
  if (cluster.IsRoot()) PrintDepthReport(depth);
  if (CoversAllViews(s.stage, workspace.model.views.size())) {
    const FusionReport fusion = Fuse(workspace, s, cluster);
    // Cleanup, meshing and the report are rank 0's; the other ranks are done.
    if (!cluster.IsRoot()) return 0;
    return FinishRun(s, argv, workspace, depth, &fusion, load_seconds, start);
  }
  if (!cluster.IsRoot()) return 0;
  return FinishRun(s, argv, workspace, depth, nullptr, load_seconds, start);
}

// Rank 0's end of `run`: the fusion summary, cleanup, meshing and the report.
int FinishRun(Settings& s, const std::vector<std::string>& argv, const Workspace& workspace,
              const DepthStageReport& depth, const FusionReport* fused, double load_seconds,
              Clock::time_point start) {

  nlohmann::json report;
  report["version"] = SDMVS_VERSION;
  report["command"] = argv;
  report["workspace"] = workspace.root;
  report["format"] = workspace.format;
  report["views"] = workspace.model.views.size();
  report["device"] = depth.device;
  report["ranks"] = depth.rank_devices;
  if (!depth.deformed_offset.empty()) report["deformed_offset"] = depth.deformed_offset;
  report["photometric_scale"] = depth.photometric_scale;
  report["roi"]["source"] = workspace.has_roi ? workspace.roi_source : std::string("none");
  if (workspace.has_roi) {
    report["roi"]["min"] = {workspace.roi_min.x(), workspace.roi_min.y(), workspace.roi_min.z()};
    report["roi"]["max"] = {workspace.roi_max.x(), workspace.roi_max.y(), workspace.roi_max.z()};
  }
  report["options"]["general"] = ToJson(s.workspace_options, [](auto& o, auto&& v) {
    VisitWorkspaceOptions(o, v);
  });
  report["options"]["general"].update(
      ToJson(s.stage, [](auto& o, auto&& v) { VisitDepthStageOptions(o, v); }));
  report["options"]["PatchMatch"] = ToJson(s.patch_match, [](auto& o, auto&& v) {
    VisitPatchMatchOptions(o, v);
  });
  report["options"]["Fusion"] =
      ToJson(s.fusion, [](auto& o, auto&& v) { VisitFusionOptions(o, v); });
  report["options"]["Cleanup"] =
      ToJson(s.cleanup, [](auto& o, auto&& v) { VisitCleanupOptions(o, v); });
  report["options"]["Mesh"] = ToJson(s.mesh, [](auto& o, auto&& v) { VisitMeshOptions(o, v); });
  report["options"]["clean"] = s.run_clean;
  report["options"]["mesh"] = s.run_mesh;
  report["options"]["views"] = {s.stage.view_begin, s.stage.view_end};
  report["seconds"]["load"] = load_seconds;
  report["seconds"]["depth"] = depth.seconds;
  report["depth"] = {{"views_computed", depth.views_computed},
                     {"views_skipped", depth.views_skipped},
                     {"view_seconds", depth.view_seconds},
                     {"evaluations", depth.evaluations},
                     {"samples", depth.samples},
                     {"peak_device_bytes", depth.peak_device_bytes},
                     {"estimated_device_bytes", depth.memory.device_bytes},
                     {"estimated_host_bytes", depth.memory.host_bytes}};
  report["depth"]["computed"] = nlohmann::json::array();
  for (const ViewPassRecord& r : depth.computed) {
    report["depth"]["computed"].push_back(
        {{"view", r.view}, {"pass", r.pass}, {"rank", r.rank}, {"seconds", r.seconds},
         {"evaluations", r.evaluations}});
  }
  report["depth"]["skipped"] = nlohmann::json::array();
  for (const ViewPassRecord& r : depth.skipped) {
    report["depth"]["skipped"].push_back({{"view", r.view}, {"pass", r.pass}});
  }
  report["depth"]["weights"] = nlohmann::json::array();
  for (const PassWeights& w : depth.weights) {
    report["depth"]["weights"].push_back({{"view", w.view}, {"pass", w.pass}, {"w_ms", w.w_ms},
                                          {"w_rp", w.w_rp}, {"w_pc", w.w_pc}, {"em", w.em_log}});
  }

  if (fused != nullptr) {
    const FusionReport& fusion = *fused;
    PrintFusionReport(fusion);
    report["seconds"]["fusion"] = fusion.seconds;
    report["estimated_fusion_host_bytes"] = EstimateFusionHostBytes(workspace, s.fusion);
    report["points"] = fusion.num_points;
    if (fusion.support_plane_tested) report["roi"]["support_plane"] = SupportPlaneJson(fusion.support_plane);
    report["fused_path"] = fusion.path;
    // Clean and mesh; an output newer than its input is kept unless --overwrite.
    std::string surface_input = fusion.path;
    if (s.run_clean) {
      const std::string cleaned = InRoot(workspace.output_root, "cleaned.ply");
      if (!s.stage.overwrite && UpToDate(cleaned, fusion.path)) {
        std::cout << "cleanup: skipped, " << cleaned << " is up to date\n";
      } else {
        const CleanupReport cleanup = RunCleanup(fusion.path, cleaned, s.cleanup);
        report["seconds"]["clean"] = cleanup.seconds;
        report["cleanup"] = CleanupJson(cleanup);
      }
      report["cleaned_path"] = cleaned;
      surface_input = cleaned;
    }
    if (s.run_mesh) {
      const std::string mesh_path = InRoot(workspace.output_root, "mesh.ply");
      if (!s.stage.overwrite && UpToDate(mesh_path, surface_input)) {
        std::cout << "mesh: skipped, " << mesh_path << " is up to date\n";
      } else {
        const MeshReport mesh = RunMeshing(surface_input, mesh_path, s.mesh);
        report["seconds"]["mesh"] = mesh.seconds;
        report["mesh"] = MeshJson(mesh);
      }
      report["mesh_path"] = mesh_path;
    }
  } else {
    std::cout << "fusion: skipped, --views " << s.views << " covers only part of the "
              << workspace.model.views.size()
              << " views; run 'sdmvs fuse' when every shard is done\n";
    report["points"] = nullptr;
  }
  const double total = SecondsSince(start);
  report["seconds"]["total"] = total;
  const std::string report_path =
      (std::filesystem::path(workspace.output_root) / "sdmvs-report.json").string();
  WriteFileAtomically(report_path, [&](std::ostream& out) { out << report.dump(2) << "\n"; });
  std::cout << "report: " << report_path << "\n"
            << "total: " << Seconds(total) << "\n";
  return 0;
}

int RunDevices(const Settings& s) {
  const std::vector<DeviceInfo> devices = ListDevices();
  if (devices.empty()) {
    std::cerr << "error: no OpenCL device found; install pocl-opencl-icd\n";
    return 1;
  }
  int failures = 0;
  for (const DeviceInfo& device : devices) {
    std::cout << device.Describe() << "\n" << std::flush;
    if (s.peak_devices) {
      try {
        const DevicePeak peak = MeasurePeakGflops(device);
        std::printf("  peak: %.1f GFLOP/s fp32 multiply-add (%.3g flop in %.3f s)\n", peak.gflops,
                    peak.flops, peak.seconds);
        std::fflush(stdout);
      } catch (const std::exception& e) {
        std::cout << "  peak FAILED: " << e.what() << "\n" << std::flush;
        ++failures;
      }
    }
    if (!s.check_devices) continue;
    try {
      std::cout << "  check: " << CheckDevice(device) << "\n" << std::flush;
    } catch (const std::exception& e) {
      std::cout << "  check FAILED: " << e.what() << "\n" << std::flush;
      ++failures;
    }
  }
  if (failures > 0) {
    std::cerr << "error: " << failures << " of " << devices.size()
              << " devices failed the self-check\n";
    return 1;
  }
  return 0;
}

// Subcommands that do not spread over ranks refuse a multi-rank launch instead of every rank
// doing the same work into the same files.
void RequireOneProcess(const std::string& subcommand) {
  const int ranks = LaunchedRanks();
  if (ranks > 1) {
    throw UsageError("sdmvs " + subcommand + " runs in one process, but it was launched as " +
                     std::to_string(ranks) + " ranks: start it without mpirun / srun (only run, "
                     "depth and fuse spread over ranks)");
  }
}

// Runs `stage` on a cluster: MPI when --mpi is given or a launcher started this process, else
// this process alone. In an MPI job an error every rank agreed on (JobError) is printed by rank
// 0 and MPI shuts down cleanly; any other error was seen by this rank alone, possibly while the
// others wait for it, so it is printed and the whole job is aborted.
int RunOnCluster(Settings& s, const std::function<int(Cluster&)>& stage) {
  const bool mpi = s.mpi || LaunchedRanks() > 1 || (LaunchedRanks() == 1 && MpiBuilt());
  if (!mpi) {
    std::unique_ptr<Cluster> single = MakeSingleProcessCluster();
    return stage(*single);
  }
  if (!MpiBuilt()) {
    std::string how = "--mpi";
    if (LaunchedRanks() > 1) how = std::to_string(LaunchedRanks()) + " ranks (mpirun / srun)";
    throw UsageError(how + ": this sdmvs was built without MPI (SDMVS_WITH_MPI=OFF); install "
                     "libopenmpi-dev and rebuild, or run one process (--views i:j shards "
                     "without MPI)");
  }
  std::unique_ptr<Cluster> cluster = StartMpiCluster(s.cluster);
  if (!cluster->IsRoot()) {
    s.quiet = true;  // rank 0 prints for the job
    s.stage.quiet = true;
  }
  try {
    return stage(*cluster);
  } catch (const JobError& e) {
    std::cout << std::flush;
    if (cluster->IsRoot()) std::cerr << std::string("error: ") + e.what() + "\n" << std::flush;
    return 1;
  } catch (const std::exception& e) {
    std::cout << std::flush;
    if (cluster->size() == 1) throw;
    // When every rank fails alike (a missing workspace, say), rank 0 aborts first and its line
    // is the only one; a rank that fails alone speaks after this short wait.
    if (!cluster->IsRoot()) std::this_thread::sleep_for(std::chrono::seconds(2));
    // One write: mpirun forwards stderr in pieces, and a split line gets interleaved.
    const std::string line = "error: rank " + std::to_string(cluster->rank()) + " (" +
                             cluster->host() + "): " + e.what() + "\n";
    std::cerr << line << std::flush;
    cluster->Abort(1);
  }
  return 1;  // not reached: Abort ends the process
}

int Main(int argc, char** argv) {
  CLI::App app("sdmvs " SDMVS_VERSION
               ": multi-view stereo (PatchMatch MVS on OpenCL) from calibrated images to a "
               "fused point cloud",
               "sdmvs");
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "help for every subcommand");
  Settings s;

  CLI::App* run = app.add_subcommand(
      "run", "depth maps, fusion into fused.ply, cleanup into cleaned.ply, surface mesh.ply");
  AddWorkspaceFlags(run, s, Flags{true, true, true, true});
  AddValue(run, "--clean", s.run_clean, "run: clean fused.ply into cleaned.ply (true | false)",
           "General");
  AddValue(run, "--mesh", s.run_mesh,
           "run: reconstruct mesh.ply from cleaned.ply (or fused.ply) (true | false)", "General");
  CLI::App* depth = app.add_subcommand("depth", "depth and normal maps per view (stereo/)");
  AddWorkspaceFlags(depth, s, Flags{true, false});
  CLI::App* fuse = app.add_subcommand("fuse", "fuse existing depth maps into fused.ply");
  AddWorkspaceFlags(fuse, s, Flags{false, true});
  CLI::App* clean = app.add_subcommand(
      "clean", "CGAL cleanup of fused.ply: outliers, grid, normals, smoothing -> cleaned.ply");
  AddWorkspaceFlags(clean, s, Flags{false, false, true, false});
  AddFileFlags(clean, s, "input cloud (default <workspace>/fused.ply)",
               "output cloud (default <workspace>/cleaned.ply)");
  CLI::App* mesh = app.add_subcommand(
      "mesh", "surface reconstruction (Poisson / scale-space / advancing front) -> mesh.ply");
  AddWorkspaceFlags(mesh, s, Flags{false, false, false, true});
  AddFileFlags(mesh, s, "input cloud (default <workspace>/cleaned.ply, else fused.ply)",
               "output mesh, .ply | .obj | .off (default <workspace>/mesh.ply)");

  EvalSettings eval_settings;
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

  ExportSettings export_settings;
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

  CLI::App* devices = app.add_subcommand("devices", "list the OpenCL devices (--device ids)");
  devices->add_flag("--check", s.check_devices, "build and run a small kernel on each device");
  devices->add_flag("--peak", s.peak_devices, "measure each device's fp32 multiply-add rate (GFLOP/s)");
  CLI::App* version = app.add_subcommand("version", "print the version");
  CLI::App* help = app.add_subcommand("help", "help for sdmvs or for one subcommand");
  help->add_option("subcommand", s.help_topic,
                   "run | depth | fuse | clean | mesh | eval | export-depth | devices | version");

  if (argc > 1 && argv[1][0] != '-') {
    const std::string name = argv[1];
    bool known = false;
    for (const char* sub : {"run", "depth", "fuse", "clean", "mesh", "eval", "export-depth",
                            "devices", "version", "help"}) {
      known = known || name == sub;
    }
    if (!known) {
      std::cerr << "error: unknown subcommand '" << name
                << "': allowed values are run, depth, fuse, clean, mesh, eval, "
                   "export-depth, devices, version, help\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::string where = "sdmvs";
    for (CLI::App* sub : app.get_subcommands()) where += " " + sub->get_name();
    if (LaunchedRank() == 0) {
      std::cerr << "error: " << e.what() << " (see '" << where << " --help')\n";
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
      std::cout << app.get_subcommand(s.help_topic)->help();
    } catch (const CLI::OptionNotFound&) {
      std::cerr << "error: no subcommand '" << s.help_topic
                << "': allowed values are run, depth, fuse, clean, mesh, eval, "
                   "export-depth, devices, version, help\n";
      return 2;
    }
    return 0;
  }
  if (*devices) return RunDevices(s);
  if (*eval) {
    RequireOneProcess("eval");
    return RunEval(eval_settings);
  }
  if (*export_depth) {
    RequireOneProcess("export-depth");
    return RunExport(export_settings);
  }

  CLI::App* active = *run ? run : (*depth ? depth : (*clean ? clean : (*mesh ? mesh : fuse)));
  ConfigOrigins origins;
  if (!s.config_path.empty()) origins = ApplyConfig(active, s.config_path);
  if (active == run || active == depth) ApplyMethodAndPreset(active, s.method, s.preset, &origins);
  ParseViews(s.views, &s.stage);
  s.stage.quiet = s.quiet;
  s.fusion.max_image_size = s.workspace_options.max_image_size;
  // Without geometric passes only photometric maps exist; fuse those unless told otherwise.
  if (!s.patch_match.LastPassIsGeometric() && active != fuse) {
    CLI::Option* input_type = active->get_option_no_throw("--Fusion.input_type");
    if (input_type != nullptr && input_type->count() == 0) s.fusion.input_type = "photometric";
  }
  try {
    s.workspace_options.Check();
    if (active == run || active == depth) {
      s.patch_match.Check();
      s.stage.Check();
    }
    if (active == run || active == fuse) s.fusion.Check();
    if (active == run || active == clean) s.cleanup.Check();
    if (active == run || active == mesh) s.mesh.Check();
  } catch (const UsageError&) {
    throw;
  } catch (const Error& e) {
    RethrowWithOrigin(e, origins);
  }

  if (active == clean || active == mesh) {
    RequireOneProcess(active->get_name());
    return active == clean ? RunClean(s) : RunMesh(s);
  }
  try {
    s.cluster.Check();
  } catch (const Error& e) {
    RethrowWithOrigin(e, origins);
  }
  const std::vector<std::string> args(argv, argv + argc);
  return RunOnCluster(s, [&](Cluster& cluster) {
    if (active == run) return RunAll(s, args, cluster);
    if (active == depth) return RunDepth(s, cluster);
    return RunFuse(s, cluster);
  });
}

}  // namespace
}  // namespace sdmvs

int main(int argc, char** argv) {
  // Every problem reaches the user as our one-line error; OpenCV's own log lines would only
  // repeat it (or confuse it).
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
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
