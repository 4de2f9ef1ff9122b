// cross_device: the cross-device consistency suite (DESIGN §6). Runs the full pipeline (depth
// stage + fusion) on a synthetic scene and on the Middlebury temple at reduced size, once on
// every device present (each OpenCL device and the scalar C++ reference, `--device reference`),
// and compares every pair of devices:
//  * final (geometric, thresholded) depth maps: of the pixels valid on both, the share within
//    0.5 % relative depth (target >= 99 %); of all pixels, the share whose validity differs
//    (target <= 0.5 %); fused point counts (target within 1 %);
//  * per kernel, on one view: init, cost terms, domain argmin, update, median filter and export
//    run on both devices from one shared state (src/mvs/step_agreement.h), in the photometric
//    pass and in the first geometric pass.
//
//   cross_device [--data <dir with middlebury_templeSparseRing>] [--scenes synthetic,temple]
//                [--configs defaults,sd-mvs] [--devices all | <id>,reference,...]
//                [--max_image_size 160] [--temple_views 5] [--synth_views 5]
//                [--synth_width 160] [--synth_height 120] [--kernel_view 1] [--seed 0]
//                [--seed_baseline] [--output <scratch dir>] [--keep]
//
// --seed_baseline also runs the first device with seed + 1 and prints that pair, marked as a
// baseline (no target): how far two runs of the algorithm itself spread on the scene, which
// shows how much any rounding difference between devices can grow into. Each pair also
// reports the within-0.5 % share among the "confident" pixels (both costs < 0.5).
//
// Prints a JSON line per device run ("cross_device_run") and per device pair
// ("cross_device_pair"), and a table per pair. Exit status 0 when every pair meets the targets,
// 2 when one misses, 1 on an error. Without --data (or $SDMVS_SHARED_DATA) the temple is
// skipped with a note.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cl/context.h"
#include "mvs/depth/pass_inputs.h"
#include "mvs/depth/patch_match_kernels.h"
#include "mvs/depth/problem_packing.h"
#include "mvs/reference/patch_match_reference.h"
#include "mvs/depth/step_agreement.h"
#include "sdmvs/cl/devices.h"
#include "sdmvs/core/error.h"
#include "sdmvs/eval/depth_agreement.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/depth/full_method.h"
#include "sdmvs/mvs/fusion/fusion.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "util/text_parse.h"
#include "support/scene_runs.h"

namespace fs = std::filesystem;
using sdmvs::PatchMatchOptions;

namespace {

constexpr double kDepthTolerance = 0.005;     // relative depth, DESIGN §6
constexpr double kMinWithinShare = 0.99;      // of the pixels valid on both
constexpr double kMaxValidityDiff = 0.005;    // of all pixels
constexpr double kMaxPointDiff = 0.01;        // relative fused point count

struct Settings {
  std::string data;
  std::string scenes = "synthetic,temple";
  std::string configs = "defaults,sd-mvs";
  std::string devices = "all";
  int max_image_size = 160;
  int temple_views = 5;
  int synth_views = 5;
  int synth_width = 160;
  int synth_height = 120;
  int kernel_view = 1;
  uint64_t seed = 0;
  bool seed_baseline = false;
  std::string output;
  bool keep = false;
};

double Since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

PatchMatchOptions ConfigOptions(const std::string& name) {
  if (name == "defaults") return PatchMatchOptions();  // 3 photometric sweeps, 2 geometric passes of 2
  if (name == "sd-mvs") return sdmvs::FullSdMvsOptions();
  throw sdmvs::Error("--configs '" + name + "': allowed values are defaults, sd-mvs");
}

// The first `count` views of `ws`, each keeping only the sources among them.
sdmvs::Workspace FirstViews(const sdmvs::Workspace& ws, int count) {
  sdmvs::Require(count >= 2 && count <= static_cast<int>(ws.model.views.size()),
                 "--temple_views " + std::to_string(count) + ": must be in 2.." +
                     std::to_string(ws.model.views.size()));
  sdmvs::Workspace subset = ws;
  subset.model.views.resize(count);
  subset.problems.resize(count);
  for (sdmvs::Problem& p : subset.problems) {
    std::vector<int> kept;
    for (int s : p.srcs) {
      if (s < count) kept.push_back(s);
    }
    sdmvs::Require(!kept.empty(), "view '" + subset.model.views[p.ref].name + "' has no source among the first " +
                                      std::to_string(count) + " views (raise --temple_views)");
    p.srcs = kept;
  }
  return subset;
}

std::string FolderName(const std::string& device) {
  std::string name = device;
  for (char& c : name) {
    if (c == ':') c = '_';
  }
  return name;
}

constexpr float kConfidentCost = 0.5f;  // cost = 1 - NCC: both windows correlate at >= 0.5

// `depth` with 0 wherever the view's geometric cost is >= kConfidentCost.
sdmvs::DenseMap ConfidentOnly(sdmvs::DenseMap depth, const sdmvs::Workspace& ws, int view) {
  const sdmvs::DenseMap cost = sdmvs::ReadDenseMap(ws.CostMapPath(view, "geometric"));
  for (size_t i = 0; i < depth.data.size(); ++i) {
    if (!(cost.data[i] < kConfidentCost)) depth.data[i] = 0.0f;
  }
  return depth;
}

struct DeviceRun {
  std::string device;       // --device spelling
  std::string label;        // device, or "<device>@seed+1" for the seed baseline
  uint64_t seed = 0;
  std::string description;
  sdmvs::Workspace ws;      // with this run's output_root
  double depth_seconds = 0, fusion_seconds = 0;
  size_t points = 0;
};

// Steps of one device for `problem`; OpenCL contexts are made once per device.
class StepFactory {
 public:
  std::unique_ptr<sdmvs::PatchMatchSteps> Make(const std::string& device, const PatchMatchOptions& options,
                                               const sdmvs::PackedProblem& problem) {
    if (sdmvs::IsReferenceDevice(device)) {
      return std::make_unique<sdmvs::reference::ReferenceSteps>(options, problem);
    }
    auto it = contexts_.find(device);
    if (it == contexts_.end()) {
      it = contexts_.emplace(device, std::make_unique<sdmvs::ocl::ClContext>(sdmvs::SelectDevice(device))).first;
    }
    return std::make_unique<sdmvs::KernelSteps>(*it->second, options, problem);
  }

 private:
  std::map<std::string, std::unique_ptr<sdmvs::ocl::ClContext>> contexts_;
};

nlohmann::json StepJson(const sdmvs::StepAgreement& s) {
  return {{"pixels", s.pixels},           {"same", s.SameShare()},
          {"cost_within_1e-4", s.CostWithinShare()}, {"selected", s.SelectedShare()},
          {"max_cost_diff", s.max_cost_diff}, {"max_depth_diff", s.max_depth_diff}};
}

struct PassSteps {
  std::string pass;  // photometric | geometric
  std::vector<sdmvs::StepAgreement> steps;
};

std::vector<PassSteps> KernelAgreement(StepFactory& factory, const DeviceRun& a, const DeviceRun& b,
                                       const PatchMatchOptions& options, int view) {
  std::vector<PassSteps> result;
  sdmvs::PassInputs inputs(a.ws, options, sdmvs::SegmentationOptions{});
  for (int pass = 0; pass <= std::min(1, options.num_geom_passes); ++pass) {
    const sdmvs::PatchMatchInput in = inputs.Input(view, pass);
    const sdmvs::PackedProblem problem = sdmvs::PackProblem(in, options);
    auto sa = factory.Make(a.device, options, problem);
    auto sb = factory.Make(b.device, options, problem);
    result.push_back({pass == 0 ? "photometric" : "geometric", sdmvs::CompareSteps(*sa, *sb, problem, 2)});
  }
  return result;
}

int Run(int argc, char** argv) {
  CLI::App app("cross_device: the pipeline on every device pair, compared (DESIGN §6)", "cross_device");
  Settings s;
  if (const char* env = std::getenv("SDMVS_SHARED_DATA")) s.data = env;
  app.add_option("--data", s.data, "folder holding middlebury_templeSparseRing (default $SDMVS_SHARED_DATA)");
  app.add_option("--scenes", s.scenes, "synthetic,temple")->capture_default_str();
  app.add_option("--configs", s.configs, "defaults,sd-mvs")->capture_default_str();
  app.add_option("--devices", s.devices, "all (every OpenCL device + reference) or a list of --device specs")
      ->capture_default_str();
  app.add_option("--max_image_size", s.max_image_size, "temple: pixels, longest side")->capture_default_str();
  app.add_option("--temple_views", s.temple_views, "temple: the first N views of the ring")->capture_default_str();
  app.add_option("--synth_views", s.synth_views, "synthetic: views")->capture_default_str();
  app.add_option("--synth_width", s.synth_width, "synthetic: width, pixels")->capture_default_str();
  app.add_option("--synth_height", s.synth_height, "synthetic: height, pixels")->capture_default_str();
  app.add_option("--kernel_view", s.kernel_view, "view whose kernels are compared step by step")
      ->capture_default_str();
  app.add_option("--seed", s.seed, "RNG seed of every run")->capture_default_str();
  app.add_flag("--seed_baseline", s.seed_baseline,
               "also run the first device with seed + 1 and print that pair: the algorithm's own "
               "run-to-run spread, against which the device pairs can be judged (not a target)");
  app.add_option("--output", s.output, "scratch folder (default: a fresh temp folder, removed unless --keep)");
  app.add_flag("--keep", s.keep, "keep the scratch folder");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  const auto start = std::chrono::steady_clock::now();

  std::vector<std::string> devices;
  if (s.devices == "all") {
    for (const sdmvs::DeviceInfo& d : sdmvs::ListDevices()) devices.push_back(d.Id());
    devices.push_back(sdmvs::reference::kReferenceDeviceName);
  } else {
    devices = sdmvs::text::SplitList(s.devices);
  }
  sdmvs::Require(devices.size() >= 2, "--devices '" + s.devices + "': needs two or more devices to compare");
  for (const std::string& d : devices) std::printf("device %s\n", sdmvs::DescribeDepthDevice(d).c_str());

  const bool own_scratch = s.output.empty();
  if (own_scratch) {
    s.output = (fs::temp_directory_path() / ("cross_device_" + std::to_string(::getpid()))).string();
  }
  fs::create_directories(s.output);

  bool all_pass = true;
  StepFactory factory;
  std::vector<std::string> summary;
  for (const std::string& scene : sdmvs::text::SplitList(s.scenes)) {
    sdmvs::Workspace base;
    if (scene == "synthetic") {
      sdmvs::SynthOptions synth;
      synth.num_views = s.synth_views;
      synth.width = s.synth_width;
      synth.height = s.synth_height;
      synth.gt_surface_points = 1000;
      const std::string dir = (fs::path(s.output) / "synthetic").string();
      sdmvs::WriteSyntheticScene(sdmvs::RenderSyntheticScene(synth), dir);
      base = sdmvs::LoadWorkspace(dir, sdmvs::WorkspaceOptions{});
    } else if (scene == "temple") {
      const fs::path root = fs::path(s.data) / "middlebury_templeSparseRing";
      if (s.data.empty() || !fs::is_directory(root)) {
        std::printf("temple: skipped (no %s; pass --data)\n", root.string().c_str());
        continue;
      }
      sdmvs::WorkspaceOptions wo;
      wo.max_image_size = s.max_image_size;
      base = FirstViews(sdmvs::LoadWorkspace(root.string(), wo), s.temple_views);
    } else {
      throw sdmvs::Error("--scenes '" + scene + "': allowed values are synthetic, temple");
    }
    const sdmvs::Camera& c0 = base.model.views[0].camera;
    for (const std::string& config : sdmvs::text::SplitList(s.configs)) {
      const PatchMatchOptions options = ConfigOptions(config);
      std::vector<DeviceRun> runs;
      std::vector<std::pair<std::string, uint64_t>> specs;
      for (const std::string& device : devices) specs.emplace_back(device, s.seed);
      if (s.seed_baseline) specs.emplace_back(devices.front(), s.seed + 1);
      for (const auto& [device, seed] : specs) {
        DeviceRun run;
        run.device = device;
        run.seed = seed;
        run.label = seed == s.seed ? device : device + "@seed+1";
        run.description = sdmvs::DescribeDepthDevice(device);
        run.ws = base;
        run.ws.output_root = (fs::path(s.output) / scene / config / FolderName(run.label)).string();
        PatchMatchOptions run_options = options;
        run_options.seed = seed;
        sdmvs::DepthStageOptions stage;
        stage.device = device;
        stage.quiet = true;
        stage.overwrite = true;
        stage.write_previews = false;
        const auto t0 = std::chrono::steady_clock::now();
        sdmvs::RunDepthStage(run.ws, run_options, stage);
        run.depth_seconds = Since(t0);
        const auto t1 = std::chrono::steady_clock::now();
        run.points = sdmvs::RunFusion(run.ws, sdmvs::FusionOptions{}, true).num_points;
        run.fusion_seconds = Since(t1);
        nlohmann::json line = {{"bench", "cross_device_run"}, {"scene", scene}, {"config", config},
                               {"device", device}, {"seed", seed}, {"description", run.description},
                               {"views", run.ws.model.views.size()}, {"width", c0.width}, {"height", c0.height},
                               {"depth_seconds", run.depth_seconds}, {"fusion_seconds", run.fusion_seconds},
                               {"points", run.points}};
        std::cout << line.dump() << std::endl;
        runs.push_back(std::move(run));
      }
      for (size_t i = 0; i < runs.size(); ++i) {
        for (size_t j = i + 1; j < runs.size(); ++j) {
          const DeviceRun& a = runs[i];
          const DeviceRun& b = runs[j];
          const bool baseline = a.seed != b.seed;
          if (a.seed != b.seed && a.device != b.device) continue;  // only the first device's seeds
          sdmvs::DepthAgreement depth, confident;
          for (size_t v = 0; v < a.ws.model.views.size(); ++v) {
            const sdmvs::DenseMap da = sdmvs::ReadDenseMap(a.ws.DepthMapPath(v, "geometric"));
            const sdmvs::DenseMap db = sdmvs::ReadDenseMap(b.ws.DepthMapPath(v, "geometric"));
            depth.Add(sdmvs::CompareDepthMaps(da, db, kDepthTolerance));
            confident.Add(sdmvs::CompareDepthMaps(ConfidentOnly(da, a.ws, v), ConfidentOnly(db, b.ws, v),
                                                  kDepthTolerance));
          }
          const double point_diff = std::fabs(static_cast<double>(a.points) - static_cast<double>(b.points)) /
                                    std::max<double>(1.0, static_cast<double>(std::max(a.points, b.points)));
          const bool pass = depth.WithinShare() >= kMinWithinShare &&
                            depth.ValidityDiffShare() <= kMaxValidityDiff && point_diff <= kMaxPointDiff;
          if (!baseline) all_pass = all_pass && pass;
          const int view = std::min<int>(s.kernel_view, static_cast<int>(a.ws.model.views.size()) - 1);
          std::vector<PassSteps> kernels;
          if (!baseline) kernels = KernelAgreement(factory, a, b, options, view);

          nlohmann::json line = {{"bench", "cross_device_pair"}, {"scene", scene}, {"config", config},
                                 {"a", a.label}, {"b", b.label}, {"baseline", baseline},
                                 {"views", a.ws.model.views.size()},
                                 {"pixels", depth.pixels}, {"valid_a", depth.valid_a}, {"valid_b", depth.valid_b},
                                 {"valid_both", depth.valid_both}, {"within_0.5pct", depth.WithinShare()},
                                 {"validity_differs", depth.ValidityDiffShare()},
                                 {"confident_valid_both", confident.valid_both},
                                 {"confident_within_0.5pct", confident.WithinShare()},
                                 {"max_rel_diff", depth.max_rel_diff}, {"points_a", a.points},
                                 {"points_b", b.points}, {"points_diff", point_diff}, {"pass", pass},
                                 {"kernel_view", view}};
          for (const PassSteps& p : kernels) {
            for (const sdmvs::StepAgreement& st : p.steps) line["kernels"][p.pass][st.step] = StepJson(st);
          }
          std::cout << line.dump() << std::endl;

          std::printf("\n== %s %dx%d x %zu views, %s: %s vs %s%s ==\n", scene.c_str(), c0.width, c0.height,
                      a.ws.model.views.size(), config.c_str(), a.label.c_str(), b.label.c_str(),
                      baseline ? " (seed baseline, not a target)" : "");
          std::printf("%-34s %12s %12s %8s\n", "final depth maps", "measured", "target", "");
          std::printf("%-34s %11.3f%% %12s %8s\n", "valid on both within 0.5 %", 100 * depth.WithinShare(),
                      ">= 99 %", depth.WithinShare() >= kMinWithinShare ? "ok" : "MISS");
          std::printf("%-34s %11.3f%% %12s %8s\n", "validity differs", 100 * depth.ValidityDiffShare(),
                      "<= 0.5 %", depth.ValidityDiffShare() <= kMaxValidityDiff ? "ok" : "MISS");
          std::printf("%-34s %5zu/%-6zu %11s %8s\n", "fused points", a.points, b.points, "within 1 %",
                      point_diff <= kMaxPointDiff ? "ok" : "MISS");
          std::printf("  (valid %zu / %zu of %zu pixels; fused points differ by %.3f %%; of the %zu pixels\n"
                      "   valid on both with both costs < %.1f, %.3f %% within 0.5 %%)\n",
                      depth.valid_a, depth.valid_b, depth.pixels, 100 * point_diff, confident.valid_both,
                      kConfidentCost, 100 * confident.WithinShare());
          if (!kernels.empty()) std::printf("%-12s %-14s %7s %9s %11s %9s %10s %10s\n", "pass", "kernel", "pixels", "same",
                      "cost<=1e-4", "selected", "max dcost", "max ddepth");
          for (const PassSteps& p : kernels) {
            for (const sdmvs::StepAgreement& st : p.steps) {
              char selected[32] = "-";
              if (st.step == "init" || st.step == "update") std::snprintf(selected, sizeof(selected), "%.5f", st.SelectedShare());
              std::printf("%-12s %-14s %7zu %9.5f %11.5f %9s %10.2e %10.2e\n", p.pass.c_str(), st.step.c_str(),
                          st.pixels, st.SameShare(), st.CostWithinShare(), selected, st.max_cost_diff,
                          st.max_depth_diff);
            }
          }
          char row[256];
          std::snprintf(row, sizeof(row), "%-9s %-8s %-10s %-13s %9.3f%% %9.3f%% %9.3f%% %8zu %8zu %7.3f%% %s",
                        scene.c_str(), config.c_str(), a.label.c_str(), b.label.c_str(),
                        100 * depth.WithinShare(), 100 * confident.WithinShare(), 100 * depth.ValidityDiffShare(),
                        a.points, b.points, 100 * point_diff, baseline ? "baseline" : pass ? "PASS" : "MISS");
          summary.push_back(row);
        }
      }
    }
  }
  std::printf("\n%-9s %-8s %-10s %-13s %10s %10s %10s %8s %8s %8s\n", "scene", "config", "a", "b", "within.5%",
              "confident", "valid-diff", "points a", "points b", "pts diff");
  for (const std::string& row : summary) std::printf("%s\n", row.c_str());
  std::printf("total %.1f s\n", Since(start));
  if (own_scratch && !s.keep) fs::remove_all(s.output);
  return all_pass ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) { return sdmvs::bench::RunMain(Run, argc, argv); }
