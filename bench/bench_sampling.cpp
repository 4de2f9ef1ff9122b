// bench_sampling: how much of a device's fp32 peak the matching cost's inner loop can reach at
// all. It times the same synthetic NCC workload (kernels/sampling_ceiling.cl: 36 bilinear
// samples per evaluation through a per-evaluation homography, nothing else of
// CheckerboardUpdate) in five layouts — today's per-pixel one, the same reading a quad image,
// one float16 lane per pixel with gathered bilinear pairs, the same reading the quad image,
// and that layout with contiguous loads instead of gathers — and counts its samples with the
// cost kernels' flop model (CostFlopsPerSample), so its GFLOP/s compare directly with
// bench_depth's "cost kernels" line. The four real layouts are checked against the C++ twin
// on a subset of pixels. One JSON line on stdout, a table on stderr.
//
//   bench_sampling [--width 576] [--height 400] [--hypotheses 9] [--warps 8] [--repeats 3]
//                  [--device auto] [--no_peak]
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>

#include "cl/context.h"
#include "sampling/sampling_ceiling_reference.h"
#include "sampling/sampling_ceiling.h"
#include "sdmvs/cl/devices.h"
#include "sdmvs/core/error.h"
#include "sdmvs/mvs/depth/patch_match.h"

using namespace sdmvs;

int main(int argc, char** argv) {
  CLI::App app{"bench_sampling: the matching cost's inner loop alone, five layouts"};
  SamplingWorkload workload;
  int repeats = 3;
  std::string device = "auto";
  bool no_peak = false;
  app.add_option("--width", workload.width, "output pixels per row (multiple of 16)");
  app.add_option("--height", workload.height, "output rows");
  app.add_option("--hypotheses", workload.num_hypotheses, "planes per pixel");
  app.add_option("--warps", workload.num_warps, "homographies (sources) per plane");
  app.add_option("--repeats", repeats, "timed launches per layout (the fastest counts)");
  app.add_option("--device", device, "auto | cpu | gpu | <platform>:<device>");
  app.add_flag("--no_peak", no_peak, "skip the device peak measurement");
  CLI11_PARSE(app, argc, argv);
  try {
    workload.Check();
    const DeviceInfo info = SelectDevice(device);
    const double peak = no_peak ? 0.0 : MeasurePeakGflops(info).gflops;
    const double flops_per_sample = CostFlopsPerSample(PatchMatchOptions{});
    ocl::ClContext ctx(info);
    const std::vector<float> image =
        reference::SamplingCeilingImage(workload.image_width(), workload.image_height(), workload.seed);
    nlohmann::json line = {{"bench", "sampling"}, {"device", info.Describe()}, {"width", workload.width},
                           {"height", workload.height}, {"hypotheses", workload.num_hypotheses},
                           {"warps", workload.num_warps}, {"samples", workload.samples()},
                           {"cost_flops_per_sample", flops_per_sample}, {"device_peak_gflops", peak}};
    std::fprintf(stderr, "%-16s %9s %11s %9s %7s %12s\n", "layout", "seconds", "Gsamples/s", "GFLOP/s", "%peak",
                 "twin error");
    for (SamplingLayout layout : AllSamplingLayouts()) {
      const SamplingRun run = RunSamplingWorkload(ctx, layout, workload, repeats);
      const double rate = workload.samples() / run.seconds;
      const double gflops = rate * flops_per_sample * 1e-9;
      nlohmann::json l = {{"seconds", run.seconds}, {"samples_per_second", rate}, {"gflops", gflops},
                          {"share_of_peak", peak > 0 ? gflops / peak : 0.0}};
      double worst = -1;  // the contiguous layout's values are not the cost: not checked
      if (SamplingLayoutComputesCost(layout)) {
        worst = 0;
        const size_t pixels = run.costs.size();
        for (size_t p = 0; p < pixels; p += 97) {
          const int x = static_cast<int>(p % workload.width), y = static_cast<int>(p / workload.width);
          const double twin = reference::SamplingCeilingCost(
              image, workload.image_width(), workload.image_height(), x + reference::kSamplingMargin,
              y + reference::kSamplingMargin, workload.num_hypotheses, workload.num_warps);
          worst = std::max(worst, std::fabs(run.costs[p] - twin));
        }
        l["max_twin_error"] = worst;
        Require(worst < 1e-3, std::string("bench_sampling: layout ") + SamplingLayoutName(layout) +
                                  " disagrees with the C++ twin by " + std::to_string(worst));
      }
      line["layouts"][SamplingLayoutName(layout)] = l;
      char share[16] = "-";
      if (peak > 0) std::snprintf(share, sizeof(share), "%.1f%%", 100.0 * gflops / peak);
      std::fprintf(stderr, "%-16s %9.3f %11.3f %9.1f %7s %12s\n", SamplingLayoutName(layout), run.seconds,
                   rate * 1e-9, gflops, share, worst < 0 ? "(not cost)" : std::to_string(worst).c_str());
    }
    if (peak > 0) std::fprintf(stderr, "device peak %.1f GFLOP/s; %.1f flop per sample\n", peak, flops_per_sample);
    std::cout << line.dump() << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
