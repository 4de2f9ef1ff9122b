// Depth-map error: synthetic maps with a known error distribution, different resolutions,
// workspace-level evaluation with pooled counts, and the shared Middlebury GT files.
#include "sdmvs/eval/depth_eval.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/io/dense_map_io.h"
#include "test_support.h"

namespace sdmvs {
namespace {

// GT 10 + x/100 everywhere except an unknown last row; estimate per pixel index i % 20:
// 0..9 exact, 10..14 +1.5 %, 15..17 -5 %, 18..19 missing.
void MakeMaps(int width, int height, DenseMap* depth, DenseMap* gt) {
  *gt = DenseMap(width, height, 1);
  *depth = DenseMap(width, height, 1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float g = y == height - 1 ? 0.0f : 10.0f + x / 100.0f;
      gt->At(x, y) = g;
      const int bucket = (y * width + x) % 20;
      float d = g;
      if (bucket >= 10 && bucket < 15) d = g * 1.015f;
      if (bucket >= 15 && bucket < 18) d = g * 0.95f;
      if (bucket >= 18) d = 0;
      depth->At(x, y) = d;
    }
  }
}

TEST(DepthEval, KnownErrorDistribution) {
  DenseMap depth, gt;
  MakeMaps(100, 41, &depth, &gt);  // 4000 GT-valid pixels, a whole number of 20-cycles
  const DepthEvalResult r = EvaluateDepthMap(depth, gt);
  EXPECT_EQ(r.gt_valid, 4000u);
  EXPECT_EQ(r.estimated, 3600u);
  EXPECT_DOUBLE_EQ(r.valid_share, 0.9);
  EXPECT_DOUBLE_EQ(r.within_1pct, 0.5);
  EXPECT_DOUBLE_EQ(r.within_2pct, 0.75);
  EXPECT_NEAR(r.within_1pct_of_estimated, 10.0 / 18, 1e-12);
  EXPECT_NEAR(r.within_2pct_of_estimated, 15.0 / 18, 1e-12);
  EXPECT_NEAR(r.mean_rel_error, (5 * 0.015 + 3 * 0.05) / 18, 1e-6);
  EXPECT_NEAR(r.median_rel_error, 0.0, 1e-7);  // 10 of 18 exact
  // Width 100 is a multiple of 20, so bucket b holds columns x = b + 20k (k = 0..4, mean
  // b + 40), where GT = 10 + x / 100.
  double abs_sum = 0;
  for (int b = 10; b < 15; ++b) abs_sum += (10 + (b + 40) / 100.0) * 0.015;
  for (int b = 15; b < 18; ++b) abs_sum += (10 + (b + 40) / 100.0) * 0.05;
  EXPECT_NEAR(r.mean_abs_error, abs_sum / 18, 1e-5);
}

TEST(DepthEval, SmallerMapIsComparedWithTheGtPixelUnderItsCentre) {
  DenseMap gt(200, 100, 1, 20.0f);
  for (int x = 0; x < 200; ++x) gt.At(x, 0) = 0;  // unknown first row
  DenseMap depth(100, 50, 1, 20.1f);               // +0.5 % everywhere
  const DepthEvalResult r = EvaluateDepthMap(depth, gt);
  // Map row 0 samples GT row 1 (centre 0.5 * 2 = 1.0): every map pixel has GT.
  EXPECT_EQ(r.gt_valid, 5000u);
  EXPECT_DOUBLE_EQ(r.within_1pct, 1.0);
  EXPECT_NEAR(r.mean_abs_error, 0.1, 1e-5);
  EXPECT_THROW(EvaluateDepthMap(DenseMap(100, 70, 1, 1.0f), gt), Error);  // aspect differs
  EXPECT_THROW(EvaluateDepthMap(DenseMap(200, 100, 3, 1.0f), gt), Error);
}

TEST(DepthEval, WorkspacePoolsViews) {
  const std::string ws = test::TempDir();
  DenseMap depth, gt;
  MakeMaps(100, 41, &depth, &gt);
  WriteDenseMap(ws + "/gt/a.png.depth.bin", gt);
  WriteDenseMap(ws + "/stereo/depth_maps/a.png.geometric.bin", depth);
  DenseMap perfect = gt;
  WriteDenseMap(ws + "/gt/b.png.depth.bin", gt);
  WriteDenseMap(ws + "/stereo/depth_maps/b.png.geometric.bin", perfect);
  WriteDenseMap(ws + "/gt/c.png.depth.bin", gt);  // no estimate: skipped
  const auto results = EvaluateDepthMaps(ws, "geometric");
  ASSERT_EQ(results.size(), 3u);
  EXPECT_EQ(results[0].name, "a.png");
  EXPECT_EQ(results[1].name, "b.png");
  EXPECT_EQ(results[2].name, "all");
  EXPECT_EQ(results[2].gt_valid, 8000u);
  EXPECT_DOUBLE_EQ(results[2].within_1pct, (2000.0 + 4000.0) / 8000.0);
  const nlohmann::json j = nlohmann::json::parse(DepthEvalToJson(results));
  EXPECT_EQ(j.size(), 3u);
  EXPECT_DOUBLE_EQ(j[2]["within_1pct"].get<double>(), 0.75);
  EXPECT_THROW(EvaluateDepthMaps(ws, "photometric"), Error);
  EXPECT_THROW(EvaluateDepthMaps(ws + "/nothing", "geometric"), Error);
}

TEST(DepthEval, SharedMiddleburyGtReadsAsItsOwnPerfectEstimate) {
  const std::string data = test::SharedDataDir();
  SDMVS_SKIP_IF_MISSING(data.empty(), "no shared data");
  const std::string scene = data + "/middlebury2005_Art_halfsize";
  const DenseMap gt = ReadDenseMap(scene + "/gt/view1.png.depth.bin");
  ASSERT_EQ(gt.width, 695);
  ASSERT_EQ(gt.height, 555);
  const std::string ws = test::TempDir();
  std::filesystem::create_directories(ws + "/gt");
  std::filesystem::copy_file(scene + "/gt/view1.png.depth.bin", ws + "/gt/view1.png.depth.bin");
  DenseMap biased = gt;
  for (float& d : biased.data) d *= 1.004f;  // the 0.4 % offset seen with OpenMVS
  WriteDenseMap(ws + "/stereo/depth_maps/view1.png.geometric.bin", biased);
  const auto results = EvaluateDepthMaps(ws, "geometric");
  ASSERT_EQ(results.size(), 2u);
  EXPECT_GT(results[0].gt_valid, 0.99 * 695 * 555);  // 99.8 % known per the README
  EXPECT_DOUBLE_EQ(results[0].within_1pct, 1.0);
  EXPECT_NEAR(results[0].median_rel_error, 0.004, 1e-5);
}

// GT on a disparity lattice, depth = K / D with integer D: the lattice is found, and the
// one-step share counts estimates within one disparity step of the GT's.
TEST(DepthEval, DisparityLatticeAndOneStepShare) {
  const double K = 5560;
  DenseMap gt(200, 10, 1), depth(200, 10, 1);
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 200; ++x) {
      const int D = 50 + x;                        // 50 .. 249
      gt.At(x, y) = static_cast<float>(K / D);
      // Disparity errors by row: 0, +0.3, -0.9, +1.5 and -2 steps, then 0 again.
      const double err[10] = {0, 0.3, -0.9, 1.5, -2, 0, 0, 0, 0, 0};
      depth.At(x, y) = static_cast<float>(K / (D + err[y]));
    }
  }
  EXPECT_NEAR(DisparityLatticeScale(gt), K, 1e-6 * K);
  const DepthEvalResult r = EvaluateDepthMap(depth, gt);
  EXPECT_NEAR(r.disparity_scale, K, 1e-6 * K);
  EXPECT_DOUBLE_EQ(r.within_one_step, 0.8);  // rows 3 and 4 miss
  EXPECT_NEAR(r.median_step_error, 0.0, 1e-3);
  // Off the lattice (a smooth depth ramp): no scale, no step figures.
  DenseMap smooth(100, 10, 1);
  for (int i = 0; i < 1000; ++i) smooth.data[i] = 10.0f + 0.001f * i;
  EXPECT_EQ(DisparityLatticeScale(smooth), 0.0);
  EXPECT_EQ(EvaluateDepthMap(smooth, smooth).disparity_scale, 0.0);
}

// The shared Middlebury GT is K / D with the K of the data README: 5560 (Art), 5128 (Aloe).
TEST(DepthEval, SharedMiddleburyGtIsOnItsDisparityLattice) {
  const std::string data = test::SharedDataDir();
  SDMVS_SKIP_IF_MISSING(data.empty(), "no shared data");
  const std::pair<const char*, double> scenes[] = {{"middlebury2005_Art_halfsize", 5560},
                                                   {"middlebury2006_Aloe_halfsize", 5128}};
  for (const auto& [scene, K] : scenes) {
    for (const char* view : {"view1", "view5"}) {
      const DenseMap gt = ReadDenseMap(data + "/" + scene + "/gt/" + view + ".png.depth.bin");
      EXPECT_NEAR(DisparityLatticeScale(gt), K, 1e-4 * K) << scene << " " << view;
    }
  }
}

}  // namespace
}  // namespace sdmvs
