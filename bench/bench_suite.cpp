// bench_suite: the performance benchmark in one command. Runs the full pipeline's
// timed stages (depth maps, fusion) on up to three scenes — the Middlebury temple, the
// Robovision walnut (reduced with --walnut_size) and a synthetic scene of about one megapixel
// per view (rendered here with a fixed seed) — and prints, per scene and stage and per kernel
// (OpenCL profiling events): wall time, hypothesis x source (x sample) evaluations per second,
// achieved GFLOP/s of the cost kernels against the device peak measured in the same process,
// peak host RSS and device bytes allocated. One JSON line per record on stdout, a short table
// on stderr.
//
//   bench_suite --data /work/shared/data [--scratch DIR] [--scenes temple,walnut,synth]
//               [--preset fast|default|high] [--method baseline|sdmvs] [--device auto]
//               [--temple_size N] [--walnut_size 640] [--synth_width 1152 --synth_height 864]
//               [--synth_views 8] [--warmup] [--no_peak]
//
// Fixed settings: seed 0 for PatchMatch, seed 1 for the synthetic scene; every view is
// recomputed (overwrite); fusion at its defaults. --warmup first runs each scene at 96 pixels
// so that the programs come from the kernel cache when the timed run starts.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "sdmvs/cl/devices.h"
#include "sdmvs/core/error.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/depth/full_method.h"
#include "sdmvs/mvs/fusion/fusion.h"
#include "sdmvs/mvs/depth/patch_match.h"
#include "sdmvs/mvs/depth/patch_match_options.h"
#include "sdmvs/util/process_memory.h"
#include "sdmvs/mvs/depth/preset_options.h"
#include "sdmvs/synth/synthetic_scene.h"

namespace {

namespace fs = std::filesystem;

struct Scene {
  std::string name;
  std::string path;
  int max_image_size = 0;  // pixels; 0 = full
  bool has_box = false;    // published bounding box: report the fused points inside it
  Eigen::Vector3f box_min, box_max;
};

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

int Run(int argc, char** argv) {
  CLI::App app("bench_suite: depth + fusion on the temple, the walnut and a 1-megapixel "
               "synthetic scene; JSON lines on stdout, a table on stderr",
               "bench_suite");
  std::string data, scratch, scenes_text = "temple,walnut,synth", preset_name = "default",
                            method = "baseline", device = "auto";
  int temple_size = -1, walnut_size = 640, synth_width = 1152, synth_height = 864, synth_views = 8;
  bool warmup = false, no_peak = false;
  app.add_option("--data", data, "folder with middlebury_templeSparseRing/ and robovision_walnut_*/");
  app.add_option("--scratch", scratch, "scratch folder (default: a fresh temp folder, removed)");
  app.add_option("--scenes", scenes_text, "comma-separated: temple, walnut, synth")->capture_default_str();
  app.add_option("--preset", preset_name, "fast | default | high (sources, scales, iterations, size)")
      ->capture_default_str();
  app.add_option("--method", method, "baseline (ACMMP-class defaults) | sdmvs (every SD-MVS part)")
      ->capture_default_str();
  app.add_option("--device", device, "auto | cpu | gpu | <platform>:<device>")->capture_default_str();
  app.add_option("--temple_size", temple_size, "temple max_image_size; -1 = the preset's")
      ->capture_default_str();
  app.add_option("--walnut_size", walnut_size, "walnut max_image_size (1280x1024 at 0)")
      ->capture_default_str();
  app.add_option("--synth_width", synth_width, "synthetic scene width, pixels")->capture_default_str();
  app.add_option("--synth_height", synth_height, "synthetic scene height, pixels")->capture_default_str();
  app.add_option("--synth_views", synth_views, "synthetic scene views")->capture_default_str();
  app.add_flag("--warmup", warmup, "run every scene at 96 px first (programs into the kernel cache)");
  app.add_flag("--no_peak", no_peak, "skip the device peak measurement");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  const sdmvs::PresetOptions preset = sdmvs::PresetNamed(preset_name);
  sdmvs::PatchMatchOptions options;
  if (method == "sdmvs") {
    options = sdmvs::FullSdMvsOptions();
  } else if (method != "baseline") {
    throw sdmvs::Error("--method '" + method + "': expected baseline or sdmvs");
  }
  sdmvs::WorkspaceOptions base_workspace;
  sdmvs::FusionOptions preset_fusion;
  preset.Apply(&base_workspace, &options, &preset_fusion);
  options.seed = 0;
  options.Check();

  const bool own_scratch = scratch.empty();
  if (own_scratch) {
    scratch = (fs::temp_directory_path() / ("sdmvs-suite-" + std::to_string(getpid()))).string();
  }
  fs::create_directories(scratch);

  std::vector<Scene> scenes;
  std::stringstream list(scenes_text);
  for (std::string name; std::getline(list, name, ',');) {
    Scene s;
    s.name = name;
    if (name == "temple") {
      s.path = data + "/middlebury_templeSparseRing";
      s.max_image_size = temple_size >= 0 ? temple_size : preset.max_image_size;
      // Published tight bounding box (data README) grown by 5 mm on every side.
      s.has_box = true;
      s.box_min = Eigen::Vector3f(-0.073568f, 0.021728f, -0.012445f) - Eigen::Vector3f::Constant(0.005f);
      s.box_max = Eigen::Vector3f(0.028855f, 0.181892f, 0.062736f) + Eigen::Vector3f::Constant(0.005f);
    } else if (name == "walnut") {
      s.path = data + "/robovision_walnut_2016_10_24__17_43_17";
      s.max_image_size = walnut_size;
    } else if (name == "synth") {
      s.path = scratch + "/synth_scene";
      sdmvs::SynthOptions synth;
      synth.num_views = synth_views;
      synth.width = synth_width;
      synth.height = synth_height;
      synth.seed = 1;
      synth.supersample = 1;  // rendering time, not the benchmark's subject
      synth.gt_surface_points = 1000;
      const auto render_start = std::chrono::steady_clock::now();
      sdmvs::SynthWriteOptions write;
      write.gt_views = "none";
      sdmvs::WriteSyntheticScene(sdmvs::RenderSyntheticScene(synth), s.path, write);
      std::fprintf(stderr, "synth: rendered %d views %dx%d in %.1f s\n", synth_views, synth_width,
                   synth_height, Seconds(render_start));
      s.max_image_size = 0;
    } else {
      throw sdmvs::Error("--scenes: unknown scene '" + name + "': expected temple, walnut or synth");
    }
    if ((name == "temple" || name == "walnut") && (data.empty() || !fs::is_directory(s.path))) {
      std::fprintf(stderr, "%s: no %s (--data), skipped\n", name.c_str(), s.path.c_str());
      continue;
    }
    scenes.push_back(s);
  }

  double peak_gflops = 0;
  const sdmvs::DeviceInfo device_info = sdmvs::SelectDevice(device);
  if (!no_peak) peak_gflops = sdmvs::MeasurePeakGflops(device_info).gflops;
  const double flops_per_sample = sdmvs::CostFlopsPerSample(options);

  struct Row {
    std::string scene, stage;
    double seconds = 0, evals_per_second = 0, gflops = 0, share = 0;
    uint64_t rss = 0, device_bytes = 0;
    std::string note;
  };
  std::vector<Row> rows;
  std::vector<std::pair<std::string, nlohmann::json>> kernel_rows;

  for (const Scene& scene : scenes) {
    sdmvs::WorkspaceOptions wo = base_workspace;
    wo.max_image_size = scene.max_image_size;
    wo.output_path = scratch + "/" + scene.name;
    sdmvs::DepthStageOptions stage;
    stage.device = device;
    stage.overwrite = true;
    stage.quiet = true;
    stage.write_previews = false;
    if (warmup) {
      sdmvs::WorkspaceOptions small = wo;
      small.max_image_size = 96;
      small.output_path = scratch + "/" + scene.name + "_warmup";
      sdmvs::PatchMatchOptions quick = options;
      quick.num_iterations = 1;
      quick.num_geom_passes = std::min(1, options.num_geom_passes);
      quick.num_geom_iterations = 1;
      sdmvs::RunDepthStage(sdmvs::LoadWorkspace(scene.path, small), quick, stage);
    }
    const bool rss_reset = sdmvs::ResetPeakResidentBytes();
    const auto load_start = std::chrono::steady_clock::now();
    const sdmvs::Workspace workspace = sdmvs::LoadWorkspace(scene.path, wo);
    const double load_seconds = Seconds(load_start);
    const sdmvs::DepthStageReport depth = sdmvs::RunDepthStage(workspace, options, stage);
    const uint64_t depth_rss = sdmvs::PeakResidentBytes();
    double pixels = 0, sources = 0, pixel_sources = 0;
    for (size_t v = 0; v < workspace.model.views.size(); ++v) {
      const double p = static_cast<double>(workspace.model.views[v].camera.width) *
                       workspace.model.views[v].camera.height;
      pixels += p;
      sources += workspace.problems[v].srcs.size();
      pixel_sources += p * workspace.problems[v].srcs.size();
    }
    const size_t num_views = workspace.model.views.size();
    const double compute_seconds =
        std::accumulate(depth.view_seconds.begin(), depth.view_seconds.end(), 0.0);
    double cost_kernel_seconds = 0, device_seconds = 0;
    for (const auto& [name, k] : depth.kernels) {
      device_seconds += k.seconds;
      if (name == "CheckerboardUpdate" || name == "InitHypotheses") cost_kernel_seconds += k.seconds;
    }
    const double cost_gflops =
        cost_kernel_seconds > 0 ? depth.samples * flops_per_sample / cost_kernel_seconds * 1e-9 : 0.0;
    // Measured: the sample lanes of every evaluation (levels a pixel samples, its window's lanes).
    const double samples_per_eval = depth.evaluations > 0 ? depth.samples / depth.evaluations : 0.0;

    nlohmann::json common = {{"bench", "suite"}, {"version", SDMVS_VERSION}, {"scene", scene.name},
                             {"device", depth.device}, {"preset", preset.name}, {"method", method}};
    nlohmann::json d = common;
    d["stage"] = "depth";
    d["views"] = num_views;
    d["megapixels_per_view"] = num_views ? pixels / num_views / 1e6 : 0.0;
    d["sources_per_view"] = num_views ? sources / num_views : 0.0;
    d["max_image_size"] = scene.max_image_size;
    d["load_seconds"] = load_seconds;
    d["wall_seconds"] = depth.seconds;
    d["view_pass_seconds_sum"] = compute_seconds;
    d["device_seconds"] = device_seconds;
    d["evaluations"] = depth.evaluations;
    d["evaluations_per_second"] = depth.seconds > 0 ? depth.evaluations / depth.seconds : 0.0;
    d["samples"] = depth.samples;
    d["sample_evaluations_per_second"] = depth.seconds > 0 ? depth.samples / depth.seconds : 0.0;
    d["samples_per_evaluation"] = samples_per_eval;
    d["cost_flops_per_sample"] = flops_per_sample;
    d["cost_kernel_gflops"] = cost_gflops;
    d["device_peak_gflops"] = peak_gflops;
    d["cost_kernel_share_of_peak"] = peak_gflops > 0 ? cost_gflops / peak_gflops : 0.0;
    d["peak_host_rss_bytes"] = depth_rss;
    d["peak_host_rss_per_scene"] = rss_reset;
    d["peak_device_bytes"] = depth.peak_device_bytes;
    d["estimated_device_bytes"] = depth.memory.device_bytes;  // the up-front estimate (largest pass)
    std::cout << d.dump() << std::endl;
    rows.push_back({scene.name, "depth", depth.seconds, d["evaluations_per_second"].get<double>(),
                    cost_gflops, peak_gflops > 0 ? cost_gflops / peak_gflops : 0.0, depth_rss,
                    depth.peak_device_bytes, ""});

    // The evaluations are counted per pixel, not per kernel. InitHypotheses scores every source
    // once per pixel and launch (kernels/init.cl; one launch per view pass), CheckerboardUpdate
    // the rest; each kernel's samples at the stage's mean lanes per evaluation.
    double init_evaluations = 0;
    if (depth.kernels.count("InitHypotheses") && num_views > 0) {
      init_evaluations = std::min(depth.evaluations, pixel_sources *
                                  depth.kernels.at("InitHypotheses").launches / num_views);
    }
    for (const auto& [name, k] : depth.kernels) {
      nlohmann::json kj = common;
      kj["stage"] = "kernel";
      kj["kernel"] = name;
      kj["launches"] = k.launches;
      kj["device_seconds"] = k.seconds;
      kj["share_of_device_time"] = device_seconds > 0 ? k.seconds / device_seconds : 0.0;
      if (name == "CheckerboardUpdate" || name == "InitHypotheses") {
        const double evals = name == "InitHypotheses" ? init_evaluations : depth.evaluations - init_evaluations;
        const double gflops =
            k.seconds > 0 ? evals * samples_per_eval * flops_per_sample / k.seconds * 1e-9 : 0.0;
        kj["evaluations"] = evals;
        kj["evaluations_per_second"] = k.seconds > 0 ? evals / k.seconds : 0.0;
        kj["gflops"] = gflops;
        kj["share_of_peak"] = peak_gflops > 0 ? gflops / peak_gflops : 0.0;
      }
      std::cout << kj.dump() << std::endl;
      kernel_rows.emplace_back(scene.name, kj);
    }

    sdmvs::FusionOptions fusion = preset_fusion;
    if (options.num_geom_passes == 0) fusion.input_type = "photometric";
    fusion.max_image_size = scene.max_image_size;
    const sdmvs::FusionReport fused = sdmvs::RunFusion(workspace, fusion, true);
    nlohmann::json f = common;
    f["stage"] = "fusion";
    f["wall_seconds"] = fused.seconds;
    f["points"] = fused.num_points;
    f["peak_host_rss_bytes"] = sdmvs::PeakResidentBytes();
    std::string note = std::to_string(fused.num_points) + " points";
    if (scene.has_box) {
      const sdmvs::PointCloud cloud = sdmvs::ReadPly(fused.path);
      size_t inside = 0;
      for (const Eigen::Vector3f& p : cloud.points) {
        if ((p.array() >= scene.box_min.array()).all() && (p.array() <= scene.box_max.array()).all()) ++inside;
      }
      const double share = cloud.points.empty() ? 0.0 : static_cast<double>(inside) / cloud.points.size();
      f["points_in_bbox_5mm"] = inside;
      f["share_in_bbox_5mm"] = share;
      char text[64];
      std::snprintf(text, sizeof(text), ", %.2f %% in bbox+5mm", 100.0 * share);
      note += text;
    }
    std::cout << f.dump() << std::endl;
    rows.push_back({scene.name, "fusion", fused.seconds, 0, 0, 0, f["peak_host_rss_bytes"].get<uint64_t>(), 0, note});
    rows.push_back({scene.name, "total", depth.seconds + fused.seconds, 0, 0, 0, 0, 0, ""});
  }

  std::fprintf(stderr, "\npreset %s, method %s, device peak %.1f GFLOP/s\n", preset.name.c_str(),
               method.c_str(), peak_gflops);
  std::fprintf(stderr, "%-7s %-7s %9s %12s %8s %7s %9s %9s  %s\n", "scene", "stage", "wall_s",
               "evals/s", "GFLOP/s", "%peak", "RSS_MiB", "dev_MiB", "");
  for (const Row& r : rows) {
    std::fprintf(stderr, "%-7s %-7s %9.2f %12.3g %8.2f %7.1f %9.1f %9.1f  %s\n", r.scene.c_str(),
                 r.stage.c_str(), r.seconds, r.evals_per_second, r.gflops, 100.0 * r.share,
                 r.rss / 1048576.0, r.device_bytes / 1048576.0, r.note.c_str());
  }
  std::fprintf(stderr, "%-7s %-26s %8s %10s %6s %10s %8s %6s\n", "scene", "kernel", "launches",
               "device_s", "%dev", "evals/s", "GFLOP/s", "%peak");
  for (const auto& [scene, k] : kernel_rows) {
    std::fprintf(stderr, "%-7s %-26s %8lld %10.3f %6.1f", scene.c_str(),
                 k["kernel"].get<std::string>().c_str(), k["launches"].get<long long>(),
                 k["device_seconds"].get<double>(), 100.0 * k["share_of_device_time"].get<double>());
    if (k.contains("gflops")) {
      std::fprintf(stderr, " %10.3g %8.2f %6.1f", k["evaluations_per_second"].get<double>(),
                   k["gflops"].get<double>(), 100.0 * k["share_of_peak"].get<double>());
    }
    std::fprintf(stderr, "\n");
  }
  if (own_scratch) {
    std::error_code ignored;
    fs::remove_all(scratch, ignored);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
