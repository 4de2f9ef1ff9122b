// CompareDepthMaps on hand-made maps: every count and share the cross-device criteria use.
#include <gtest/gtest.h>

#include "sdmvs/core/error.h"
#include "sdmvs/eval/depth_agreement.h"

namespace sdmvs {
namespace {

TEST(DepthAgreement, CountsWithinValidityAndTheRelativeTolerance) {
  DenseMap a(3, 2, 1), b(3, 2, 1);
  a.data = {1.0f, 2.0f, 3.0f, 0.0f, 5.0f, 6.0f};
  b.data = {1.004f, 2.02f, 0.0f, 4.0f, 5.0f, 0.0f};
  const DepthAgreement r = CompareDepthMaps(a, b, 0.005);
  EXPECT_EQ(r.pixels, 6u);
  EXPECT_EQ(r.valid_a, 5u);
  EXPECT_EQ(r.valid_b, 4u);
  EXPECT_EQ(r.valid_both, 3u);         // pixels 0, 1, 4
  EXPECT_EQ(r.within, 2u);             // 0.4 % and 0 % in, 1 % out
  EXPECT_EQ(r.validity_differs, 3u);   // pixels 2, 3, 5
  EXPECT_NEAR(r.max_rel_diff, 0.02 / 2.02, 1e-6);
  EXPECT_NEAR(r.WithinShare(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.ValidityDiffShare(), 0.5, 1e-12);
  DepthAgreement pooled;
  pooled.Add(r);
  pooled.Add(r);
  EXPECT_EQ(pooled.valid_both, 6u);
  EXPECT_NEAR(pooled.WithinShare(), 2.0 / 3.0, 1e-12);
}

TEST(DepthAgreement, RejectsMapsOfDifferentSizes) {
  EXPECT_THROW(CompareDepthMaps(DenseMap(3, 2, 1), DenseMap(2, 3, 1), 0.005), Error);
  EXPECT_THROW(CompareDepthMaps(DenseMap(3, 2, 3), DenseMap(3, 2, 3), 0.005), Error);
}

}  // namespace
}  // namespace sdmvs
