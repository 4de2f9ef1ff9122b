// Cleanup: outlier removal on a sphere with 5 % box noise, normal estimation + orientation,
// grid simplification, smoothing, options, RunCleanup with colours and visibility.
#include "sdmvs/geometry/point_cleanup.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "sdmvs/core/error.h"
#include "sphere_samples.h"
#include "test_support.h"

namespace sdmvs {
namespace {

const Eigen::Vector3f kCentre(0.3f, -0.2f, 1.5f);
constexpr float kRadius = 1.0f;
constexpr size_t kInliers = 20000;
constexpr size_t kNoise = 1000;  // 5 % of the inliers

// Inliers first, then noise (noise = index >= kInliers); colours encode the index.
PointCloud NoisySphere() {
  PointCloud cloud;
  std::vector<Eigen::Vector3f> normals;
  cloud.points = test::SampleSphere(kInliers, kCentre, kRadius, 7, &normals);
  // The sphere's spacing is about sqrt(4 pi / 20000) = 0.025; noise keeps 2 spacings away.
  const std::vector<Eigen::Vector3f> noise = test::SampleBoxNoise(kNoise, kCentre, kRadius, 0.05f, 8);
  cloud.points.insert(cloud.points.end(), noise.begin(), noise.end());
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    cloud.colors.push_back({static_cast<uint8_t>(i & 255), static_cast<uint8_t>((i >> 8) & 255),
                            static_cast<uint8_t>((i >> 16) & 255)});
    cloud.visibility.push_back({static_cast<uint32_t>(i)});
  }
  return cloud;
}

// Counts survivors by their original index (carried in the visibility list).
void CountSurvivors(const PointCloud& cleaned, size_t* inliers, size_t* noise) {
  *inliers = *noise = 0;
  for (const auto& vis : cleaned.visibility) {
    if (vis[0] < kInliers) {
      ++*inliers;
    } else {
      ++*noise;
    }
  }
}

TEST(Cleanup, OutlierRemovalByPercentRemovesBoxNoise) {
  const PointCloud cloud = NoisySphere();
  CleanupOptions options;
  options.outlier_percent = 5.2;   // the noise share is 1000 / 21000 = 4.76 %
  options.estimate_normals = "never";
  CleanupReport report;
  const PointCloud cleaned = CleanPointCloud(cloud, options, &report);
  size_t inliers = 0, noise = 0;
  CountSurvivors(cleaned, &inliers, &noise);
  EXPECT_LE(noise, kNoise / 10) << "at least 90 % of the noise must go";
  EXPECT_GE(inliers, kInliers * 99 / 100) << "less than 1 % of the inliers may go";
  ASSERT_EQ(report.steps.size(), 4u);
  EXPECT_EQ(report.steps[0].name, "outliers");
  EXPECT_TRUE(report.steps[0].ran);
  EXPECT_EQ(report.steps[0].points_in, kInliers + kNoise);
  EXPECT_EQ(report.steps[0].points_out, cleaned.points.size());
  EXPECT_FALSE(report.steps[1].ran);
  EXPECT_EQ(report.points_out, cleaned.points.size());
  // Attributes follow their points.
  for (size_t i = 0; i < cleaned.points.size(); ++i) {
    const uint32_t original = cleaned.visibility[i][0];
    ASSERT_EQ(cleaned.points[i], cloud.points[original]);
    ASSERT_EQ(cleaned.colors[i], cloud.colors[original]);
  }
}

TEST(Cleanup, OutlierRemovalByDistanceRemovesBoxNoise) {
  const PointCloud cloud = NoisySphere();
  CleanupOptions options;
  // The inliers' RMS distance to 24 neighbours: median 0.048, 99.9th percentile 0.066, max
  // 0.075 (measured); noise 0.05 off the surface scores about sqrt(0.05^2 + 0.048^2) = 0.07.
  options.outlier_distance = 0.07;
  options.estimate_normals = "never";
  const PointCloud cleaned = CleanPointCloud(cloud, options, nullptr);
  size_t inliers = 0, noise = 0;
  CountSurvivors(cleaned, &inliers, &noise);
  EXPECT_LE(noise, kNoise / 10);
  EXPECT_GE(inliers, kInliers * 99 / 100);
}

TEST(Cleanup, DefaultPercentRemovesTwoPercent) {
  const PointCloud cloud = NoisySphere();
  CleanupOptions options;
  options.estimate_normals = "never";
  const PointCloud cleaned = CleanPointCloud(cloud, options, nullptr);
  const size_t removed = cloud.points.size() - cleaned.points.size();
  EXPECT_NEAR(static_cast<double>(removed), 0.02 * cloud.points.size(), 2.0);
}

// Share of normals pointing outward within `max_degrees` of the radial direction.
double OutwardShare(const PointCloud& cloud, double max_degrees) {
  size_t good = 0;
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3f radial = (cloud.points[i] - kCentre).normalized();
    const double cosine = cloud.normals[i].normalized().dot(radial);
    if (cosine >= std::cos(max_degrees * M_PI / 180)) ++good;
  }
  return static_cast<double>(good) / cloud.points.size();
}

TEST(Cleanup, EstimatesAndOrientsNormalsOutwardOnASphere) {
  PointCloud cloud;
  cloud.points = test::SampleSphere(kInliers, kCentre, kRadius, 11, nullptr);
  CleanupOptions options;
  options.remove_outliers = false;
  CleanupReport report;
  const PointCloud cleaned = CleanPointCloud(cloud, options, &report);
  ASSERT_EQ(cleaned.normals.size(), cleaned.points.size());
  EXPECT_TRUE(report.steps[2].ran);
  EXPECT_GE(cleaned.points.size(), kInliers * 999 / 1000);  // a connected sphere: all reached
  EXPECT_GT(OutwardShare(cleaned, 5.0), 0.99) << report.steps[2].note;
}

TEST(Cleanup, FillsMissingNormalsConsistentlyWithExistingOnes) {
  PointCloud cloud;
  std::vector<Eigen::Vector3f> truth;
  cloud.points = test::SampleSphere(kInliers, kCentre, kRadius, 12, &truth);
  cloud.normals = truth;
  // Existing normals point INWARD (as if seen from a camera inside); every tenth is missing.
  for (size_t i = 0; i < cloud.normals.size(); ++i) {
    cloud.normals[i] = i % 10 == 0 ? Eigen::Vector3f::Zero() : Eigen::Vector3f(-truth[i]);
  }
  CleanupOptions options;
  options.remove_outliers = false;
  const PointCloud cleaned = CleanPointCloud(cloud, options, nullptr);
  ASSERT_EQ(cleaned.points.size(), cloud.points.size());
  size_t kept = 0, filled_inward = 0, filled = 0;
  for (size_t i = 0; i < cleaned.points.size(); ++i) {
    if (i % 10 != 0) {
      kept += cleaned.normals[i] == cloud.normals[i] ? 1 : 0;
    } else {
      ++filled;
      filled_inward += cleaned.normals[i].dot(-truth[i]) > std::cos(5 * M_PI / 180) ? 1 : 0;
    }
  }
  EXPECT_EQ(kept, kInliers - filled) << "mode 'missing' keeps the existing normals";
  EXPECT_GT(static_cast<double>(filled_inward) / filled, 0.99);

  options.estimate_normals = "always";
  const PointCloud recomputed = CleanPointCloud(cloud, options, nullptr);
  PointCloud flipped = recomputed;
  for (auto& n : flipped.normals) n = -n;  // inward -> outward for OutwardShare
  EXPECT_GT(OutwardShare(flipped, 5.0), 0.99);
}

TEST(Cleanup, NeverLeavesNormalsAlone) {
  PointCloud cloud;
  cloud.points = test::SampleSphere(500, kCentre, kRadius, 13, nullptr);
  CleanupOptions options;
  options.estimate_normals = "never";
  EXPECT_TRUE(CleanPointCloud(cloud, options, nullptr).normals.empty());
}

TEST(Cleanup, GridSimplificationKeepsOnePointPerCell) {
  PointCloud cloud;
  // 10 x 10 x 1 cells of 0.1, 5 points in each, well inside the cell.
  for (int x = 0; x < 10; ++x) {
    for (int y = 0; y < 10; ++y) {
      for (int k = 0; k < 5; ++k) {
        cloud.points.emplace_back(0.1f * x + 0.03f + 0.01f * k, 0.1f * y + 0.05f, 0.05f);
      }
    }
  }
  CleanupOptions options;
  options.remove_outliers = false;
  options.estimate_normals = "never";
  options.grid_cell = 0.1;
  CleanupReport report;
  const PointCloud cleaned = CleanPointCloud(cloud, options, &report);
  EXPECT_EQ(cleaned.points.size(), 100u);
  EXPECT_TRUE(report.steps[1].ran);
  EXPECT_EQ(report.steps[1].points_in, 500u);
  EXPECT_EQ(report.steps[1].points_out, 100u);
}

TEST(Cleanup, BilateralSmoothingReducesNoise) {
  PointCloud cloud;
  std::vector<Eigen::Vector3f> normals;
  cloud.points = test::SampleSphere(5000, kCentre, kRadius, 14, &normals);
  std::mt19937_64 rng(15);
  std::normal_distribution<float> gauss(0.0f, 0.01f);
  for (size_t i = 0; i < cloud.points.size(); ++i) cloud.points[i] += gauss(rng) * normals[i];
  cloud.normals = normals;
  auto rms_radial_error = [](const PointCloud& c) {
    double sum = 0;
    for (const auto& p : c.points) sum += std::pow((p - kCentre).norm() - kRadius, 2);
    return std::sqrt(sum / c.points.size());
  };
  CleanupOptions options;
  options.remove_outliers = false;
  options.smooth_iterations = 2;
  const PointCloud smoothed = CleanPointCloud(cloud, options, nullptr);
  ASSERT_EQ(smoothed.points.size(), cloud.points.size());
  EXPECT_LT(rms_radial_error(smoothed), 0.7 * rms_radial_error(cloud));
}

TEST(Cleanup, OptionsAreChecked) {
  CleanupOptions options;
  EXPECT_NO_THROW(options.Check());
  options.estimate_normals = "sometimes";
  try {
    options.Check();
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("estimate_normals"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("missing, always, never"), std::string::npos);
  }
  options = CleanupOptions();
  options.outlier_percent = 120;
  EXPECT_THROW(options.Check(), Error);
  options = CleanupOptions();
  options.outlier_neighbors = 1;
  EXPECT_THROW(options.Check(), Error);
  options = CleanupOptions();
  options.grid_cell = -1;
  EXPECT_THROW(options.Check(), Error);
}

TEST(Cleanup, RejectsInconsistentClouds) {
  PointCloud cloud;
  cloud.points = test::SampleSphere(100, kCentre, kRadius, 16, nullptr);
  cloud.normals.resize(10);
  EXPECT_THROW(CleanPointCloud(cloud, CleanupOptions(), nullptr), Error);
  cloud.normals.clear();
  cloud.points[3].x() = NAN;
  EXPECT_THROW(CleanPointCloud(cloud, CleanupOptions(), nullptr), Error);
  // Tiny clouds are passed through, not crashed on.
  PointCloud tiny;
  tiny.points = {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 0, 0)};
  CleanupReport report;
  EXPECT_EQ(CleanPointCloud(tiny, CleanupOptions(), &report).points.size(), 2u);
  EXPECT_FALSE(report.steps[0].ran);
}

TEST(Cleanup, RunCleanupWritesPlyAndVisibility) {
  const std::string dir = test::TempDir();
  const PointCloud cloud = NoisySphere();
  WritePlyVisibility(dir + "/fused.ply", cloud);
  CleanupOptions options;
  options.outlier_percent = 5.2;
  const CleanupReport report = RunCleanup(dir + "/fused.ply", dir + "/cleaned.ply", options);
  const PointCloud back = ReadPly(dir + "/cleaned.ply");
  EXPECT_EQ(back.points.size(), report.points_out);
  EXPECT_EQ(back.normals.size(), back.points.size());
  EXPECT_EQ(back.colors.size(), back.points.size());
  EXPECT_EQ(ReadPlyVisibility(dir + "/cleaned.ply.vis").size(), back.points.size());
  EXPECT_THROW(RunCleanup(dir + "/missing.ply", dir + "/x.ply", options), Error);
}

}  // namespace
}  // namespace sdmvs
