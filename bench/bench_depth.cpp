// bench_depth: times the depth stage on a workspace and prints ONE JSON line.
//
//   bench_depth <workspace> [--views 0:2] [--max_image_size 640] [--iterations 3]
//               [--geom_passes 2] [--geom_iterations 2] [--device auto] [--max_src_images 10]
//
// Outputs go to a scratch folder (default: a fresh folder under the system temp dir, removed
// afterwards unless --keep); every view is recomputed (overwrite), so nothing is resumed.
// With --views and geometric passes, every view first runs all passes but the last, untimed
// (prep_seconds), because the geometric passes read the sources' maps of the previous pass.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <string>

#include "sdmvs/core/error.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/cl/devices.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/depth/full_method.h"
#include "sdmvs/mvs/depth/patch_match.h"
#include "sdmvs/mvs/depth/patch_match_options.h"
#include "sdmvs/util/process_memory.h"
#include "support/scene_runs.h"

namespace {

int Run(int argc, char** argv) {
  CLI::App app("bench_depth: time the sdmvs depth stage; prints one JSON line", "bench_depth");
  std::string workspace_path, views, output_path;
  sdmvs::WorkspaceOptions workspace_options;
  sdmvs::PatchMatchOptions options;
  sdmvs::DepthStageOptions stage;
  bool keep = false, peak = false;
  int cost_scales = 0;
  std::string method = "baseline";
  app.add_option("workspace", workspace_path, "workspace folder")->required();
  app.add_option("--views", views, "i:j, views i..j-1 (default: all)");
  app.add_option("--max_image_size", workspace_options.max_image_size, "pixels; 0 = full")
      ->capture_default_str();
  app.add_option("--max_src_images", workspace_options.max_src_images, "sources per view")
      ->capture_default_str();
  app.add_option("--iterations", options.num_iterations, "photometric iterations")
      ->capture_default_str();
  app.add_option("--geom_passes", options.num_geom_passes, "geometric passes")
      ->capture_default_str();
  app.add_option("--geom_iterations", options.num_geom_iterations, "iterations per geometric pass")
      ->capture_default_str();
  app.add_option("--device", stage.device, "auto | cpu | gpu | <platform>:<device>")
      ->capture_default_str();
  app.add_option("--seed", options.seed, "RNG seed")->capture_default_str();
  app.add_option("--output_path", output_path, "scratch folder for the maps");
  app.add_flag("--keep", keep, "keep the scratch folder");
  app.add_option("--method", method, "baseline (the ACMMP-class defaults) | sdmvs (every SD-MVS part on)")
      ->capture_default_str();
  app.add_option("--cost_scales", cost_scales, "cost levels (1..3); 0 = the method's")
      ->check(CLI::Range(0, 3))
      ->capture_default_str();
  app.add_flag("--peak", peak, "also measure the device's fp32 peak and report the cost kernel's share");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  if (method == "sdmvs") {
    const uint64_t seed = options.seed;
    const int iterations[3] = {options.num_iterations, options.num_geom_passes, options.num_geom_iterations};
    options = sdmvs::FullSdMvsOptions();
    options.seed = seed;
    options.num_iterations = iterations[0];
    options.num_geom_passes = iterations[1];
    options.num_geom_iterations = iterations[2];
  } else if (method != "baseline") {
    throw sdmvs::Error("--method '" + method + "': expected baseline or sdmvs");
  }
  if (cost_scales > 0) options.cost_scales = cost_scales;
  if (!views.empty()) {
    const size_t colon = views.find(':');
    sdmvs::Require(colon != std::string::npos, "--views '" + views + "': expected i:j");
    try {
      stage.view_begin = colon == 0 ? 0 : std::stoi(views.substr(0, colon));
      stage.view_end = colon + 1 == views.size() ? -1 : std::stoi(views.substr(colon + 1));
    } catch (const std::logic_error&) {
      throw sdmvs::Error("--views '" + views + "': expected i:j with whole numbers");
    }
  }
  const bool own_output = output_path.empty();
  if (own_output) {
    output_path = (std::filesystem::temp_directory_path() /
                   ("sdmvs-bench-" + std::to_string(getpid())))
                      .string();
  }
  workspace_options.output_path = output_path;
  stage.overwrite = true;
  stage.quiet = true;
  stage.write_previews = false;

  const auto load_start = std::chrono::steady_clock::now();
  const sdmvs::Workspace workspace = sdmvs::LoadWorkspace(workspace_path, workspace_options);
  const double load_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - load_start).count();
  const int num_views = static_cast<int>(workspace.model.views.size());
  const int begin = stage.view_begin;
  const int end = stage.view_end < 0 ? num_views : std::min(stage.view_end, num_views);

  // Geometric pass k of a view reads its sources' pass k-1 maps, and a source's pass k-1 reads
  // its own sources' pass k-2 maps (which may be views of the range): so when the range is not
  // every view, all views first run every pass but the last, untimed (prep_seconds).
  double prep_seconds = 0;
  if (options.num_geom_passes > 0 && (begin > 0 || end < num_views)) {
    sdmvs::PatchMatchOptions earlier = options;
    earlier.num_geom_passes = options.num_geom_passes - 1;
    sdmvs::DepthStageOptions prep = stage;
    prep.view_begin = 0;
    prep.view_end = -1;
    prep_seconds = sdmvs::RunDepthStage(workspace, earlier, prep).seconds;
  }
  const sdmvs::DepthStageReport report = sdmvs::RunDepthStage(workspace, options, stage);
  const int views_run = std::max(0, end - begin);
  const int iterations_per_view =
      options.num_iterations + options.num_geom_passes * options.num_geom_iterations;
  const double compute_seconds =
      std::accumulate(report.view_seconds.begin(), report.view_seconds.end(), 0.0);
  double pixels = 0, sources = 0;
  for (int v = begin; v < end; ++v) {
    pixels += static_cast<double>(workspace.model.views[v].camera.width) *
              workspace.model.views[v].camera.height;
    sources += workspace.problems[v].srcs.size();
  }

  nlohmann::json json;
  json["bench"] = "depth";
  json["version"] = SDMVS_VERSION;
  json["workspace"] = workspace_path;
  json["device"] = report.device;
  json["views"] = views_run;
  json["megapixels_per_view"] = views_run ? pixels / views_run / 1e6 : 0.0;
  json["sources_per_view"] = views_run ? sources / views_run : 0.0;
  json["iterations_per_view"] = iterations_per_view;
  json["load_seconds"] = load_seconds;
  json["prep_seconds"] = prep_seconds;
  json["stage_seconds"] = report.seconds;
  json["view_pass_seconds"] = report.view_seconds;  // per view and pass, in order
  json["seconds_per_view"] = views_run ? compute_seconds / views_run : 0.0;
  json["seconds_per_iteration"] =
      views_run && iterations_per_view ? compute_seconds / (views_run * iterations_per_view) : 0.0;
  json["evaluations"] = report.evaluations;
  json["evaluations_per_second"] = compute_seconds > 0 ? report.evaluations / compute_seconds : 0.0;
  json["samples"] = report.samples;
  json["samples_per_evaluation"] = report.evaluations > 0 ? report.samples / report.evaluations : 0.0;
  json["peak_host_rss_bytes"] = sdmvs::PeakResidentBytes();
  json["peak_device_bytes"] = report.peak_device_bytes;
  // Device time per kernel; the cost-evaluating kernels' flop from the sample lanes counted.
  const double cost_flops = report.samples * sdmvs::CostFlopsPerSample(options);
  double cost_kernel_seconds = 0;
  nlohmann::json kernels = nlohmann::json::object();
  for (const auto& [name, k] : report.kernels) {
    kernels[name] = {{"launches", k.launches}, {"seconds", k.seconds}};
    if (name == "CheckerboardUpdate" || name == "InitHypotheses") cost_kernel_seconds += k.seconds;
  }
  json["method"] = method;
  json["kernels"] = kernels;
  json["cost_flops_per_sample"] = sdmvs::CostFlopsPerSample(options);
  json["cost_kernel_gflops"] = cost_kernel_seconds > 0 ? cost_flops / cost_kernel_seconds * 1e-9 : 0.0;
  double peak_gflops = 0;
  if (peak) {
    peak_gflops = sdmvs::MeasurePeakGflops(sdmvs::SelectDevice(stage.device)).gflops;
    json["device_peak_gflops"] = peak_gflops;
    json["cost_kernel_share_of_peak"] = peak_gflops > 0 ? json["cost_kernel_gflops"].get<double>() / peak_gflops : 0.0;
  }
  std::cout << json.dump() << std::endl;
  std::fprintf(stderr, "%-28s %9s %10s\n", "kernel", "launches", "seconds");
  for (const auto& [name, k] : report.kernels) {
    std::fprintf(stderr, "%-28s %9lld %10.3f\n", name.c_str(), static_cast<long long>(k.launches), k.seconds);
  }
  std::fprintf(stderr, "cost kernels: %.2f GFLOP/s (%.1f sample lanes per evaluation x %.1f flop)",
               json["cost_kernel_gflops"].get<double>(), json["samples_per_evaluation"].get<double>(),
               sdmvs::CostFlopsPerSample(options));
  if (peak) std::fprintf(stderr, ", device peak %.1f GFLOP/s = %.1f %%", peak_gflops, 100.0 * json["cost_kernel_share_of_peak"].get<double>());
  std::fprintf(stderr, "\n");

  if (own_output && !keep) {
    std::error_code ignored;
    std::filesystem::remove_all(output_path, ignored);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return sdmvs::bench::RunMain(Run, argc, argv); }
