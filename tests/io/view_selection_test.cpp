// View selection: MVSNet pair scores against hand-computed angles, ranking, pair lists,
// the nearest-centre fallback and percentile depth ranges.
#include "sdmvs/io/view_selection.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A camera at `centre` looking along +z (identity rotation) or -z (flipped).
View MakeView(const std::string& name, const Eigen::Vector3d& centre, bool flipped = false) {
  View v;
  v.name = name;
  v.camera.width = 100;
  v.camera.height = 100;
  v.camera.K << 100, 0, 50, 0, 100, 50, 0, 0, 1;
  if (flipped) v.camera.R = Eigen::Vector3d(1, -1, -1).asDiagonal();
  v.camera.t = -v.camera.R * centre;
  return v;
}

// A point on the z axis at depth d seen from (+-b, 0, 0) subtends theta = 2 atan(b / d).
double DepthForAngle(double b, double theta_deg) { return b / std::tan(theta_deg * kPi / 360.0); }

TEST(ViewSelection, PairScoreMatchesMvsnetFormula) {
  Model model;
  model.views = {MakeView("a", {-1, 0, 0}), MakeView("b", {1, 0, 0}), MakeView("c", {0, 5, 0})};
  for (double theta : {5.0, 15.0, 3.0, 0.5}) {
    SparsePoint p;
    p.xyz = Eigen::Vector3d(0, 0, DepthForAngle(1, theta));
    p.views = {0, 1};
    model.points.push_back(p);
  }
  const ViewSelectionOptions o;
  // 5 deg -> 1; 15 deg -> exp(-100/200); 3 deg -> exp(-4/2); 0.5 deg -> below 1 deg, 0.
  const double expected = 1.0 + std::exp(-0.5) + std::exp(-2.0);
  EXPECT_NEAR(PairScore(model, 0, 1, o), expected, 1e-9);
  EXPECT_NEAR(PairScore(model, 1, 0, o), expected, 1e-9);
  EXPECT_EQ(PairScore(model, 0, 2, o), 0.0);  // shares no point
  EXPECT_EQ(PairScore(model, 0, 0, o), 0.0);
  ViewSelectionOptions strict = o;
  strict.min_triangulation_angle = 4;  // drops the 3 deg point
  EXPECT_NEAR(PairScore(model, 0, 1, strict), 1.0 + std::exp(-0.5), 1e-9);
  EXPECT_THROW(PairScore(model, 0, 3, o), Error);
}

TEST(ViewSelection, RanksByScoreAndComputesPercentileDepths) {
  Model model;
  // Reference 0 at the origin; 1 shares points at 5 deg (best), 2 at 20 deg, 3 at 0.2 deg.
  model.views = {MakeView("r", {0, 0, 0}), MakeView("s1", {0.0875, 0, 0}),
                 MakeView("s2", {0.3527, 0, 0}), MakeView("s3", {0.0035, 0, 0})};
  for (int k = 1; k <= 100; ++k) {
    SparsePoint p;
    p.xyz = Eigen::Vector3d(0, 0, k / 100.0 + 0.5);  // depths 0.51 .. 1.5 in view 0
    p.views = {0, 1, 2, 3};
    model.points.push_back(p);
  }
  SparsePoint behind;
  behind.xyz = Eigen::Vector3d(0, 0, -3);  // behind every camera: ignored for depth
  behind.views = {0};
  model.points.push_back(behind);
  const std::vector<Problem> problems = SelectViews(model, ViewSelectionOptions());
  ASSERT_EQ(problems.size(), 4u);
  // s3 has no point above 1 degree; s1 is nearer 5 degrees than s2.
  EXPECT_EQ(problems[0].srcs, (std::vector<int>{1, 2}));
  // Depths 0.51..1.50 step 0.01: 1st percentile at 0.51 + 0.99 * 0.01, 99th at 1.5 - 0.0099.
  EXPECT_NEAR(problems[0].depth_min, 0.75 * (0.51 + 0.0099), 1e-12);
  EXPECT_NEAR(problems[0].depth_max, 1.25 * (1.50 - 0.0099), 1e-12);
  ViewSelectionOptions one;
  one.max_src_images = 1;
  EXPECT_EQ(SelectViews(model, one)[0].srcs, (std::vector<int>{1}));
  one.max_src_images = 0;
  EXPECT_THROW(SelectViews(model, one), Error);

  // A pair list takes precedence, with the input's depth ranges.
  model.pairs = {{3, 2, 0, 3}, {0}, {}, {0}};
  model.depth_min = {2, 2, 2, 2};
  model.depth_max = {9, 9, 9, 9};
  const std::vector<Problem> paired = SelectViews(model, ViewSelectionOptions());
  EXPECT_EQ(paired[0].srcs, (std::vector<int>{3, 2}));  // self and repeats dropped
  EXPECT_EQ(paired[0].depth_min, 2);
  EXPECT_EQ(paired[0].depth_max, 9);
  EXPECT_FALSE(paired[2].srcs.empty());  // empty list: nearest-centre fallback
}

TEST(ViewSelection, FallbackUsesNearestCentresFacingTheSameWay) {
  Model model;
  model.views = {MakeView("r", {0, 0, 0}), MakeView("far", {5, 0, 0}),
                 MakeView("near_flipped", {0.5, 0, 0}, true), MakeView("near", {1, 0, 0})};
  model.depth_min = {1, 1, 1, 1};
  model.depth_max = {2, 2, 2, 2};
  const std::vector<Problem> problems = SelectViews(model, ViewSelectionOptions());
  // No points at all: fallback, nearest first, the camera facing away excluded.
  EXPECT_EQ(problems[0].srcs, (std::vector<int>{3, 1}));
  EXPECT_TRUE(problems[2].srcs.empty());  // nothing faces its way
}

TEST(ViewSelection, NoDepthRangeIsAnError) {
  Model model;
  model.views = {MakeView("lonely.png", {0, 0, 0}), MakeView("other.png", {1, 0, 0})};
  try {
    SelectViews(model, ViewSelectionOptions());
    FAIL();
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("lonely.png"), std::string::npos) << what;
    EXPECT_NE(what.find("--depth_min"), std::string::npos) << what;
    EXPECT_NE(what.find("--depth_max"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace sdmvs
