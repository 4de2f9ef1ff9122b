// bench_sweeps: what each red/black sweep of a PatchMatch pass changes. Reruns chosen view
// passes of a finished depth stage (its stereo/intermediate maps are the passes' inputs, so a
// rerun gives the same bits as the stage did) and records after every colour update:
//   * the pixels of that colour the update searched (their evaluation counter moved) and the
//     hypothesis x source evaluations it spent;
//   * the pixels whose plane changed, split by where the new plane came from: bit for bit a
//     propagation candidate's (a domain winner's plane), or a new plane (a refinement
//     candidate, or a propagated plane refined in the same update);
//   * the mean cost of the searched pixels after the update.
// Work that rarely changes a plane is where a schedule can save time. Counts, not times: the
// figures do not depend on the machine's load.
//
//   bench_sweeps <workspace> --output_path <the depth stage's output> [--views 0:2]
//                [--passes 0,1,2] [--max_image_size N] [--method acmmp|sdmvs] [--device auto]
//
// Run `sdmvs depth` (or `run`) with the same workspace options and method first. One JSON line
// per (view, pass, sweep, colour) on stdout, a table per pass on stderr.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "cl/context.h"
#include "mvs/depth/pass_inputs.h"
#include "mvs/depth/patch_match_kernels.h"
#include "mvs/depth/patch_match_steps.h"
#include "mvs/depth/problem_packing.h"
#include "sdmvs/cl/devices.h"
#include "sdmvs/core/error.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/depth/full_method.h"
#include "sdmvs/pipeline/commands.h"
#include "util/text_parse.h"
#include "support/scene_runs.h"

namespace {

using namespace sdmvs;

struct SweepRecord {
  int view = 0, pass = 0, iteration = 0, color = 0;
  size_t searched = 0;          // pixels of the colour whose evaluation counter moved
  uint64_t evaluations = 0;     // hypothesis x source evaluations of the update
  size_t changed = 0;           // pixels whose plane changed
  size_t from_propagation = 0;  // ... to a domain winner's plane, bit for bit
  double mean_cost = 0;         // over the searched pixels, after the update
};

bool SamePlane(const std::vector<float>& a, size_t i, const std::vector<float>& b, size_t j) {
  for (int c = 0; c < 4; ++c) {
    if (std::memcmp(&a[4 * i + c], &b[4 * j + c], sizeof(float)) != 0) return false;
  }
  return true;
}

int Run(int argc, char** argv) {
  CLI::App app("bench_sweeps: what every red/black sweep of a PatchMatch pass changes", "bench_sweeps");
  std::string workspace, output_path, views = "0:1", passes_text, method = "acmmp", device = "auto";
  int max_image_size = 0;
  app.add_option("workspace", workspace, "the workspace the depth stage ran on")->required();
  app.add_option("--output_path", output_path, "the depth stage's output folder (default the workspace)");
  app.add_option("--views", views, "i:j, the views to rerun")->capture_default_str();
  app.add_option("--passes", passes_text, "comma-separated passes to rerun (default all)");
  app.add_option("--max_image_size", max_image_size, "as given to the depth stage")->capture_default_str();
  app.add_option("--method", method, "acmmp | sdmvs, as given to the depth stage")->capture_default_str();
  app.add_option("--device", device, "auto | cpu | gpu | <platform>:<device>")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  WorkspaceOptions wo;
  wo.max_image_size = max_image_size;
  wo.output_path = output_path;
  const Workspace ws = LoadWorkspace(workspace, wo);
  PatchMatchOptions options = MethodOptions(method);
  options.photometric_scale = ResolvePhotometricScale(ws.model, options).photometric_scale;
  DepthStageOptions stage;
  ParseViewRange(views, &stage);
  const int num_views = static_cast<int>(ws.model.views.size());
  const int begin = stage.view_begin, end = stage.view_end < 0 ? num_views : std::min(stage.view_end, num_views);
  std::vector<int> passes;
  for (const std::string& p : text::SplitList(passes_text)) passes.push_back(std::stoi(p));
  if (passes.empty()) {
    for (int p = 0; p <= options.num_geom_passes; ++p) passes.push_back(p);
  }

  ocl::ClContext ctx(SelectDevice(device));
  PassInputs inputs(ws, options, stage.segmentation);
  for (const int pass : passes) {
    Require(pass >= 0 && pass <= options.num_geom_passes, "--passes: no pass " + std::to_string(pass));
    const PatchMatchOptions pass_options = options.ForPass(options.IsGeometricPass(pass));
    std::vector<SweepRecord> records;
    for (int view = begin; view < end; ++view) {
      PatchMatchInput in = inputs.Input(view, pass);
      in.geometric = options.IsGeometricPass(pass);
      PackedProblem problem = PackProblem(in, pass_options);
      PatchMatchPassShape shape = KernelSteps::PassShape(problem);
      problem.keep_source_costs = shape.keep_source_costs;
      KernelSteps steps(ctx, pass_options, problem);
      HypothesisState before;
      PatchMatchOutput out;
      auto observe = [&](int iteration, int color, bool done) {
        if (!done) {
          before = steps.ReadState();
          return;
        }
        const HypothesisState after = steps.ReadState();
        const std::vector<int> winners = steps.ReadWinners();
        SweepRecord r;
        r.view = view;
        r.pass = pass;
        r.iteration = iteration;
        r.color = color;
        double cost_sum = 0;
        for (size_t i = 0; i < after.costs.size(); ++i) {
          const int x = static_cast<int>(i % problem.width), y = static_cast<int>(i / problem.width);
          if (((x + y) & 1) != color) continue;
          const uint32_t spent = after.evaluations[i] - before.evaluations[i];
          if (spent == 0) continue;
          ++r.searched;
          r.evaluations += spent;
          cost_sum += after.costs[i];
          if (SamePlane(after.planes, i, before.planes, i)) continue;
          ++r.changed;
          for (int d = 0; d < 8; ++d) {
            const int w = winners[8 * i + d];
            if (w >= 0 && SamePlane(after.planes, i, before.planes, static_cast<size_t>(w))) {
              ++r.from_propagation;
              break;
            }
          }
        }
        r.mean_cost = r.searched > 0 ? cost_sum / static_cast<double>(r.searched) : 0;
        records.push_back(r);
      };
      RunPatchMatchSchedule(steps, problem, pass_options, in.em_pixels, &out, observe);
    }
    std::fprintf(stderr, "pass %d (%s), views %d:%d\n%-6s %-6s %10s %14s %10s %10s %12s %9s\n", pass,
                 options.IsGeometricPass(pass) ? "geometric" : "photometric", begin, end, "sweep",
                 "colour", "searched", "evaluations", "changed", "propagated", "changed %", "cost");
    for (const SweepRecord& r : records) {
      nlohmann::json line = {{"view", r.view},       {"pass", r.pass},
                             {"sweep", r.iteration}, {"color", r.color},
                             {"searched", r.searched}, {"evaluations", r.evaluations},
                             {"changed", r.changed}, {"from_propagation", r.from_propagation},
                             {"mean_cost", r.mean_cost}};
      std::cout << line.dump() << "\n";
      std::fprintf(stderr, "%-6d %-6d %10zu %14llu %10zu %10zu %11.2f%% %9.4f\n", r.iteration, r.color,
                   r.searched, static_cast<unsigned long long>(r.evaluations), r.changed,
                   r.from_propagation, r.searched ? 100.0 * r.changed / r.searched : 0.0, r.mean_cost);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return sdmvs::bench::RunMain(Run, argc, argv); }
