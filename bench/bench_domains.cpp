// bench_domains: speed of the propagation domain search (kernels/domains.cl), load-balanced
// work-group reduction vs serial per-pixel scan, for ACMMP's fixed domains and the deformed
// multi-level ones, on a random cost field with random boundary distances; and the memory of
// the 3-level mipmap chain relative to level 0. Prints one JSON line per configuration.
//
//   bench_domains [--width 640] [--height 480] [--repeats 10] [--device auto]
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <iostream>
#include <random>

#include "cl/context.h"
#include "mvs/depth/patch_match_programs.h"
#include "mvs/depth/pyramid.h"
#include "sdmvs/cl/devices.h"
#include "sdmvs/core/error.h"

using namespace sdmvs;

int main(int argc, char** argv) {
  CLI::App app{"bench_domains: balanced vs serial domain search"};
  int width = 640, height = 480, repeats = 10;
  std::string device = "auto";
  app.add_option("--width", width, "pixels");
  app.add_option("--height", height, "pixels");
  app.add_option("--repeats", repeats, "launches per configuration (both colours each)");
  app.add_option("--device", device, "auto | cpu | gpu | <platform>:<device>");
  CLI11_PARSE(app, argc, argv);
  try {
    ocl::ClContext ctx(SelectDevice(device));
    const size_t n = static_cast<size_t>(width) * height;
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> uc(0.0f, 2.0f);
    std::uniform_int_distribution<int> ub(0, 80);
    std::vector<float> costs(n);
    for (auto& c : costs) c = uc(rng);
    std::vector<cl_ushort> labels(n, 1);
    std::vector<cl_uchar4> boundaries;
    int widths[3], heights[3], offsets[3];
    for (int l = 0; l < 3; ++l) {
      widths[l] = width >> l;
      heights[l] = height >> l;
      offsets[l] = static_cast<int>(boundaries.size());
      for (int i = 0; i < widths[l] * heights[l]; ++i) {
        boundaries.push_back({{static_cast<cl_uchar>(ub(rng)), static_cast<cl_uchar>(ub(rng)),
                               static_cast<cl_uchar>(ub(rng)), static_cast<cl_uchar>(ub(rng))}});
      }
    }
    cl::Buffer d_costs(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, n * 4, costs.data());
    cl::Buffer d_labels(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, n * 2, labels.data());
    cl::Buffer d_bound(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, boundaries.size() * 4, boundaries.data());
    cl::Buffer d_winners(ctx.context(), CL_MEM_READ_WRITE, 8 * n * 4);
    cl::Buffer d_evals(ctx.context(), CL_MEM_READ_WRITE, n * 4);  // unread: no SKIP_UNMATCHED
    for (const char* propagation : {"acmmp", "deformed"}) {
      for (int scales : {1, 3}) {
        for (const char* search : {"balanced", "serial"}) {
          PatchMatchOptions o;
          o.propagation = propagation;
          o.prop_scales = scales;
          o.domain_search = search;
          cl::Program& program = ctx.Program({"common.cl", "domains.cl"}, DomainProgramOptions(o, ctx.info().type));
          cl::Kernel k = ctx.Kernel(program, "DomainArgmin");
          SetDomainKernelArgs(k, d_costs, width, height, d_labels, d_bound, {widths[0], widths[1], widths[2]},
                              {heights[0], heights[1], heights[2]}, {offsets[0], offsets[1], offsets[2]}, d_winners,
                              d_evals);
          auto run = [&] {
            for (int color = 0; color < 2; ++color) {
              k.setArg(8, cl_int(color));
              ctx.Launch(k, DomainGlobalSize(width, height), DomainLocalSize());
            }
            ctx.queue().finish();
          };
          run();  // warm-up (builds the work-group function)
          const auto start = std::chrono::steady_clock::now();
          for (int r = 0; r < repeats; ++r) run();
          const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / repeats;
          nlohmann::json line = {{"bench", "domains"}, {"device", ctx.info().name}, {"width", width},
                                 {"height", height}, {"propagation", propagation}, {"prop_scales", scales},
                                 {"domain_search", search}, {"seconds_per_iteration", seconds}};
          std::cout << line.dump() << std::endl;
        }
      }
    }
    std::vector<float> gray(n, 1.0f);
    const Pyramid p = BuildPyramid(gray.data(), width, height, 3);
    nlohmann::json mem = {{"bench", "mipmap_memory"}, {"level0_floats", n}, {"chain_floats", p.data.size()},
                          {"ratio", static_cast<double>(p.data.size()) / n}};
    std::cout << mem.dump() << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
