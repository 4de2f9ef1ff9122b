// The sampling-ceiling workload (sampling_ceiling.cl) against its C++ twin, on every
// test device: bench_sampling's rates are only worth printing if the four real layouts compute
// the cost they claim to. Tolerance: the sample values are the twin's bits (same float
// operations), so a total differs only by float summation — 36 samples per NCC, 12
// evaluations per pixel, each cost within ~1e-5 of the double twin on this texture — and 1e-4
// absolute on a total of up to 24 leaves a wide margin while a wrong sample, pair or lane
// moves a total by 1e-2 or more.
#include <gtest/gtest.h>

#include <cmath>

#include "sampling/sampling_ceiling_reference.h"
#include "sampling/sampling_ceiling.h"
#include "sdmvs/core/error.h"
#include "test_support.h"

namespace sdmvs {
namespace {

SamplingWorkload SmallWorkload() {
  SamplingWorkload w;
  w.width = 48;
  w.height = 6;
  w.num_hypotheses = 3;
  w.num_warps = 4;
  return w;
}

TEST(SamplingCeiling, LayoutsComputeTheTwinsCost) {
  const auto devices = test::TestDevices();
  if (devices.empty()) GTEST_SKIP() << "no OpenCL device";
  const SamplingWorkload w = SmallWorkload();
  const std::vector<float> image = reference::SamplingCeilingImage(w.image_width(), w.image_height(), w.seed);
  for (const DeviceInfo& device : devices) {
    ocl::ClContext ctx(device);
    for (SamplingLayout layout : AllSamplingLayouts()) {
      if (!SamplingLayoutComputesCost(layout)) continue;
      const SamplingRun run = RunSamplingWorkload(ctx, layout, w, 1);
      double worst = 0;
      for (int y = 0; y < w.height; ++y) {
        for (int x = 0; x < w.width; ++x) {
          const double twin = reference::SamplingCeilingCost(
              image, w.image_width(), w.image_height(), x + reference::kSamplingMargin,
              y + reference::kSamplingMargin, w.num_hypotheses, w.num_warps);
          const double got = run.costs[static_cast<size_t>(y) * w.width + x];
          worst = std::max(worst, std::fabs(got - twin));
          ASSERT_NEAR(got, twin, 1e-4) << device.Id() << " " << SamplingLayoutName(layout) << " pixel " << x
                                       << "," << y;
        }
      }
      // The totals are sums of 12 costs in (0, 2): far from 0 and 24 on this texture.
      EXPECT_GT(run.costs[0], 0.1f);
      EXPECT_LT(run.costs[0], 23.9f);
      RecordProperty(std::string(SamplingLayoutName(layout)) + "_worst_error", std::to_string(worst));
    }
    // The contiguous layout is the same arithmetic on other values: finite, not the cost.
    const SamplingRun contiguous = RunSamplingWorkload(ctx, SamplingLayout::kContiguous, w, 1);
    for (float c : contiguous.costs) ASSERT_TRUE(std::isfinite(c)) << device.Id();
  }
}

TEST(SamplingCeiling, WorkloadCheckNamesTheField) {
  SamplingWorkload w;
  w.width = 40;
  try {
    w.Check();
    FAIL() << "a width that is not a multiple of 16 passed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--width"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sdmvs
