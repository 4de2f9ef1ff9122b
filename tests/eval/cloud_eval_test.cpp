// Cloud evaluation: kd-tree results against a brute-force O(N*M) computation, a mesh GT with
// known offsets, voxel down-sampling, triangle sampling, options, RunCloudEval's JSON.
#include "sdmvs/eval/cloud_eval.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "sdmvs/core/error.h"
#include "sdmvs/geometry/surface.h"
#include "sdmvs/io/ply.h"
#include "test_support.h"

namespace sdmvs {
namespace {

std::vector<Eigen::Vector3f> RandomPoints(size_t n, uint64_t seed, float extent) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> uniform(0.0f, extent);
  std::vector<Eigen::Vector3f> points(n);
  for (auto& p : points) p = Eigen::Vector3f(uniform(rng), uniform(rng), uniform(rng));
  return points;
}

// Share of `queries` whose nearest neighbour in `targets` is within tolerance, by brute force.
double BruteForceShare(const std::vector<Eigen::Vector3f>& queries,
                       const std::vector<Eigen::Vector3f>& targets, double tolerance) {
  size_t within = 0;
  for (const auto& q : queries) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& t : targets) best = std::min(best, (q.cast<double>() - t.cast<double>()).norm());
    within += best <= tolerance ? 1 : 0;
  }
  return static_cast<double>(within) / queries.size();
}

TEST(CloudEval, MatchesBruteForce) {
  // Two independent random clouds in the unit cube: nearest distances spread over the
  // tolerances, so every tolerance splits both clouds non-trivially.
  const auto rec = RandomPoints(2000, 1, 1.0f);
  const auto gt = RandomPoints(1700, 2, 1.0f);
  CloudEvalOptions options;
  options.tolerances = {0.02, 0.04, 0.08};
  const CloudEvalResult result = EvaluateCloud(rec, gt, options);
  ASSERT_EQ(result.per_tolerance.size(), 3u);
  EXPECT_EQ(result.reconstruction_points, 2000u);
  EXPECT_EQ(result.gt_points, 1700u);
  for (const ToleranceResult& r : result.per_tolerance) {
    const double accuracy = BruteForceShare(rec, gt, r.tolerance);
    const double completeness = BruteForceShare(gt, rec, r.tolerance);
    EXPECT_GT(accuracy, 0.02);
    EXPECT_LT(accuracy, 0.98);
    EXPECT_DOUBLE_EQ(r.accuracy, accuracy) << r.tolerance;
    EXPECT_DOUBLE_EQ(r.completeness, completeness) << r.tolerance;
    EXPECT_DOUBLE_EQ(r.f1, 2 * accuracy * completeness / (accuracy + completeness));
  }
}

TEST(CloudEval, MeshGroundTruthWithKnownOffsets) {
  const std::string dir = test::TempDir();
  // GT: the unit square z = 0 as two triangles, as a mesh file.
  Mesh square;
  square.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  square.faces = {{0, 1, 2}, {0, 2, 3}};
  WriteMesh(dir + "/gt.ply", square);
  // Reconstruction: a grid over the left half at height 0.01, plus 10 % far points at z = 0.5.
  PointCloud rec;
  for (int x = 0; x <= 50; ++x) {
    for (int y = 0; y <= 100; ++y) rec.points.emplace_back(0.01f * x, 0.01f * y, 0.01f);
  }
  const size_t surface_points = rec.points.size();
  for (size_t i = 0; i < surface_points / 10; ++i) {
    rec.points.emplace_back(0.5f, 0.5f, 0.5f + 0.001f * static_cast<float>(i));
  }
  WritePly(dir + "/rec.ply", rec);

  CloudEvalOptions options;
  options.tolerances = {0.02, 0.2};
  const CloudEvalResult result = RunCloudEval(dir + "/rec.ply", dir + "/gt.ply", options, dir + "/eval.json");
  // The GT mesh is sampled at 0.02 / 4 = 0.005: about 40000 samples.
  EXPECT_NEAR(static_cast<double>(result.gt_points), 40000.0, 1000.0);
  const double expected_accuracy = static_cast<double>(surface_points) / rec.points.size();
  EXPECT_DOUBLE_EQ(result.per_tolerance[0].accuracy, expected_accuracy);
  // GT samples within 0.02 of a point 0.01 above the plane: in-plane reach sqrt(0.02^2 -
  // 0.01^2) = 0.0173 beyond x = 0.5 (the grid's own gaps, <= 0.0071, are covered).
  EXPECT_NEAR(result.per_tolerance[0].completeness, 0.5 + 0.0173, 0.01);
  EXPECT_DOUBLE_EQ(result.per_tolerance[1].accuracy, expected_accuracy) << "z = 0.5 is beyond 0.2";

  std::ifstream in(dir + "/eval.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["per_tolerance"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["per_tolerance"][0]["accuracy"].get<double>(), result.per_tolerance[0].accuracy);
  EXPECT_DOUBLE_EQ(j["per_tolerance"][1]["f1"].get<double>(), result.per_tolerance[1].f1);
  EXPECT_EQ(j["ground_truth"].get<std::string>(), dir + "/gt.ply");
}

TEST(CloudEval, SampleTrianglesIsUniformByArea) {
  const std::vector<Eigen::Vector3f> vertices = {{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {0, 0, 5}};
  // Face areas 1 and 0.5 (in the planes z = 0 and y = 0 with a different shape).
  const std::vector<std::array<uint32_t, 3>> faces = {{0, 1, 2}, {0, 2, 3}};
  const auto samples = SampleTriangles(vertices, faces, 0.01);
  const double expected = (1.0 + 2.5) / 1e-4;
  EXPECT_NEAR(static_cast<double>(samples.size()), expected, 3.0);
  size_t on_first = 0, left_half = 0;
  for (const auto& p : samples) {
    if (std::abs(p.z()) < 1e-6f) {
      ++on_first;
      // Inside the triangle x/2 + y <= 1.
      ASSERT_LE(p.x() / 2 + p.y(), 1.0f + 1e-5f);
      left_half += p.x() < 1.0f ? 1 : 0;
    }
  }
  EXPECT_NEAR(static_cast<double>(on_first), 1e4, 3.0);
  // Area of the triangle with x < 1 is 0.75 of it.
  EXPECT_NEAR(static_cast<double>(left_half) / on_first, 0.75, 0.015);
  EXPECT_EQ(SampleTriangles(vertices, faces, 0.01, 5).size(),
            SampleTriangles(vertices, faces, 0.01, 5).size());
}

TEST(CloudEval, VoxelDownsampleAveragesPerVoxel) {
  const std::vector<Eigen::Vector3f> points = {{0.1f, 0.1f, 0.1f}, {0.3f, 0.3f, 0.3f},
                                               {1.2f, 0.1f, 0.1f}, {-0.1f, 0.1f, 0.1f}};
  const auto reduced = VoxelDownsample(points, 0.5);
  ASSERT_EQ(reduced.size(), 3u);
  bool found_mean = false;
  for (const auto& p : reduced) found_mean = found_mean || (p - Eigen::Vector3f(0.2f, 0.2f, 0.2f)).norm() < 1e-6f;
  EXPECT_TRUE(found_mean);
  EXPECT_EQ(VoxelDownsample(points, 0).size(), 4u);
}

TEST(CloudEval, EmptyReconstructionAndBadOptions) {
  const auto gt = RandomPoints(100, 3, 1.0f);
  CloudEvalOptions options;
  const CloudEvalResult result = EvaluateCloud({}, gt, options);
  EXPECT_EQ(result.per_tolerance[0].accuracy, 0);
  EXPECT_EQ(result.per_tolerance[0].completeness, 0);
  EXPECT_EQ(result.per_tolerance[0].f1, 0);
  EXPECT_THROW(EvaluateCloud(gt, {}, options), Error);
  options.tolerances = {};
  EXPECT_THROW(options.Check(), Error);
  options.tolerances = {0.1, -1};
  EXPECT_THROW(options.Check(), Error);
}

}  // namespace
}  // namespace sdmvs
