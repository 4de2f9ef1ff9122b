// kernels/problem.cl PlanarPriorCost on every OpenCL device against its C++ twin
// (reference::PlanarPriorCost) and against an independent double-precision evaluation of the
// formula documented there. Tolerances: twin 1e-5 relative (one exp, a few ulps apart at most
// between a device's builtins and libm; PoCL is bit-identical), formula 1e-4 relative (float
// vs double rounding of a depth ratio squared times 5000).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cl/context.h"
#include "mvs/reference/geometry_reference.h"
#include "mvs/reference/problem_reference.h"
#include "test_support.h"

namespace sdmvs {
namespace {

const std::vector<std::string> kFiles = {"common.cl", "cost.cl", "problem.cl", "view_selection.cl",
                                         "refine.cl", "propagate.cl", "init.cl", "filter.cl",
                                         "test_blocks.cl"};

std::string Options() {
  return "-cl-std=CL1.2 -DNUM_SOURCES=3 -DNUM_VIEW_SAMPLES=15 -DWINDOW_RADIUS=5 -DWINDOW_STEP=2 "
         "-DSIGMA_SPATIAL=5.0f -DSIGMA_COLOR=3.0f";
}

// The documented formula in double precision (kernels/problem.cl, PlanarPriorCost).
double FormulaCost(double cost, bool flat, double w_ms, double depth, double prior_depth,
                   double cos_angle) {
  if (!(prior_depth > 0)) return cost;
  if (flat) cost -= w_ms * (2.0 - 0.8);
  const double rel = (depth - prior_depth) / prior_depth;
  const double sigma_n = 0.1745;
  const double e = rel * rel / (2 * 0.01 * 0.01) + std::max(1.0 - cos_angle, 0.0) / (sigma_n * sigma_n);
  const double gate = std::min(std::max(cost, 0.0) / 0.8, 1.0);
  return cost + 0.4 * gate * (1.0 - std::exp(-e));
}

TEST(PlanarPriorCost, KernelMatchesTwinAndFormula) {
  const reference::Intrinsics K{300.0f, 305.0f, 160.3f, 119.7f};
  const float w_ms = 1.0f;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> uu(0, 320), uv(0, 240), ud(2, 9), un(-0.4f, 0.4f), uc(0, 2);
  const int n = 256;
  std::vector<float> costs(n);
  std::vector<int> flat(n);
  std::vector<cl_float2> pixels(n);
  std::vector<cl_float4> planes(n), priors(n);
  std::vector<double> depth(n), prior_depth(n), cosines(n);
  for (int i = 0; i < n; ++i) {
    const float u = uu(rng), v = uv(rng);
    const auto nrm = reference::Normalize({un(rng), un(rng), -1.0f});
    const float d = ud(rng);
    planes[i] = {{nrm.x, nrm.y, nrm.z, reference::PlaneDistance(K, nrm, u, v, d)}};
    pixels[i] = {{u, v}};
    flat[i] = i % 3 == 0;
    costs[i] = flat[i] ? 2.0f * w_ms + uc(rng) * 0.1f : uc(rng);
    // Priors near (some exactly at) the hypothesis, far away, and none (every 7th item).
    const auto pn = i % 5 == 0 ? nrm : reference::Normalize({un(rng), un(rng), -1.0f});
    const float scale = i % 4 == 0 ? 1.0f : 1.0f + 0.05f * (uc(rng) - 1.0f);
    const float pd = i % 7 == 0 ? 0.0f : d * scale;
    priors[i] = {{pn.x, pn.y, pn.z, pd}};
    depth[i] = reference::DepthFromPlane(K, {planes[i].s[0], planes[i].s[1], planes[i].s[2], planes[i].s[3]}, u, v);
    prior_depth[i] = pd;
    cosines[i] = static_cast<double>(nrm.x) * pn.x + static_cast<double>(nrm.y) * pn.y + static_cast<double>(nrm.z) * pn.z;
  }
  std::vector<float> twin(n);
  for (int i = 0; i < n; ++i) {
    twin[i] = reference::PlanarPriorCost(costs[i], flat[i] != 0, w_ms, K, pixels[i].s[0], pixels[i].s[1],
                                         {planes[i].s[0], planes[i].s[1], planes[i].s[2], planes[i].s[3]},
                                         {priors[i].s[0], priors[i].s[1], priors[i].s[2], priors[i].s[3]});
    const double want = FormulaCost(costs[i], flat[i] != 0, w_ms, depth[i], prior_depth[i], cosines[i]);
    EXPECT_NEAR(twin[i], want, 1e-4 * std::max(1.0, std::fabs(want))) << "item " << i;
    if (!(prior_depth[i] > 0)) EXPECT_EQ(twin[i], costs[i]) << "no prior must leave the cost alone";
    // A flat pixel's photometric cost (COST_MAX) becomes PRIOR_FLAT_COST, and a hypothesis
    // that agrees with the prior keeps that: finite, below the output threshold 1.2.
    if (flat[i] && prior_depth[i] > 0) EXPECT_LT(twin[i], costs[i]);
  }
  // The exact-agreement case is finite and below max_output_cost for a flat pixel.
  EXPECT_NEAR(reference::PlanarPriorCost(2.0f, true, 1.0f, K, 10.5f, 20.5f, {0, 0, -1, 5}, {0, 0, -1, 5}), 0.8f, 1e-6);

  const auto devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  for (const DeviceInfo& device : devices) {
    ocl::ClContext ctx(device);
    cl::Program& program = ctx.Program(kFiles, Options(), test::TestKernelSources());
    const auto upload = [&](const auto& v) {
      using T = typename std::decay_t<decltype(v)>::value_type;
      return cl::Buffer(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, v.size() * sizeof(T),
                        const_cast<T*>(v.data()));
    };
    cl::Buffer d_costs = upload(costs), d_flat = upload(flat), d_uv = upload(pixels),
               d_planes = upload(planes), d_priors = upload(priors);
    cl::Buffer d_out(ctx.context(), CL_MEM_WRITE_ONLY, n * sizeof(float));
    cl::Kernel k = ctx.Kernel(program, "TestPlanarPriorCost");
    k.setArg(0, cl_float4{{K.fx, K.fy, K.cx, K.cy}});
    k.setArg(1, w_ms);
    k.setArg(2, d_costs);
    k.setArg(3, d_flat);
    k.setArg(4, d_uv);
    k.setArg(5, d_planes);
    k.setArg(6, d_priors);
    k.setArg(7, d_out);
    ctx.Launch(k, cl::NDRange(n), cl::NDRange(64));
    std::vector<float> got(n);
    ctx.queue().enqueueReadBuffer(d_out, CL_TRUE, 0, n * sizeof(float), got.data());
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(got[i], twin[i], 1e-5f * std::max(1.0f, std::fabs(twin[i]))) << device.Id() << " item " << i;
    }
  }
}

}  // namespace
}  // namespace sdmvs
