// UpsamplePlaneMaps (the coarse-to-fine schedule, --PatchMatch.photometric_scale): a coarse map
// of one plane comes back as the same plane at every fine pixel (depth from the fine ray,
// against the analytic depth), normals and extra channels are the nearest coarse pixel's, and
// pixels without a hypothesis, or whose plane is seen edge-on, keep the coarse depth.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Dense>

#include "sdmvs/core/camera.h"
#include "sdmvs/core/error.h"
#include "sdmvs/mvs/depth/plane_upsampling.h"

namespace sdmvs {
namespace {

Camera FineCamera() {
  Camera c;
  c.width = 64;
  c.height = 48;
  c.K << 70.0, 0.0, 31.3, 0.0, 72.0, 24.6, 0.0, 0.0, 1.0;
  return c;
}

// Depth along pixel (x, y)'s ray of the plane n . X = offset (camera frame).
double PlaneDepth(const Camera& c, double x, double y, const Eigen::Vector3d& n, double offset) {
  const Eigen::Vector3d ray = c.K.inverse() * Eigen::Vector3d(x + 0.5, y + 0.5, 1.0);
  return offset / n.dot(ray);
}

// A slanted plane in front of the camera, a coarse map of it (depth, normal, cost = pixel index).
struct PlaneScene {
  Camera fine = FineCamera();
  Camera coarse = FineCamera().Resized(32, 24);
  Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, -1.0).normalized();
  double offset = -2.0;  // n . X for the plane's points: depth ~2 at the centre
  DenseMap map = DenseMap(32, 24, 5);
  PlaneScene() {
    for (int y = 0; y < coarse.height; ++y) {
      for (int x = 0; x < coarse.width; ++x) {
        map.At(x, y, 0) = static_cast<float>(PlaneDepth(coarse, x, y, n, offset));
        for (int k = 0; k < 3; ++k) map.At(x, y, 1 + k) = static_cast<float>(n[k]);
        map.At(x, y, 4) = static_cast<float>(y * coarse.width + x);
      }
    }
  }
};

TEST(UpsamplePlaneMaps, APlaneStaysThePlaneAtEveryFinePixel) {
  const PlaneScene scene;
  const DenseMap fine = UpsamplePlaneMaps(scene.map, scene.coarse, scene.fine);
  ASSERT_EQ(fine.width, 64);
  ASSERT_EQ(fine.height, 48);
  ASSERT_EQ(fine.channels, 5);
  double worst = 0.0, worst_nearest = 0.0;
  for (int y = 0; y < fine.height; ++y) {
    for (int x = 0; x < fine.width; ++x) {
      const double truth = PlaneDepth(scene.fine, x, y, scene.n, scene.offset);
      // The float maps hold ~7 digits; the depth is ~2, so 1e-5 relative is a few ulps.
      worst = std::max(worst, std::abs(fine.At(x, y, 0) - truth) / truth);
      worst_nearest = std::max(worst_nearest, std::abs(scene.map.At(x / 2, y / 2, 0) - truth) / truth);
      for (int k = 0; k < 3; ++k) EXPECT_EQ(fine.At(x, y, 1 + k), scene.map.At(x / 2, y / 2, 1 + k));
      EXPECT_EQ(fine.At(x, y, 4), scene.map.At(x / 2, y / 2, 4)) << x << "," << y;
    }
  }
  EXPECT_LT(worst, 1e-5);
  // Copying the coarse depth (a staircase) would be off by far more on this slant.
  EXPECT_GT(worst_nearest, 1e-3);
}

TEST(UpsamplePlaneMaps, NoHypothesisAndEdgeOnPlanesKeepTheCoarseDepth) {
  PlaneScene scene;
  scene.map.At(3, 4, 0) = 0.0f;  // no hypothesis
  // A plane that contains coarse pixel (10, 10)'s viewing ray: the fine rays near it meet the
  // plane at depth ~0 (or run parallel to it), far outside [d/2, 2d].
  const Eigen::Vector3d ray = scene.coarse.K.inverse() * Eigen::Vector3d(10.5, 10.5, 1.0);
  const Eigen::Vector3d edge_on = ray.cross(Eigen::Vector3d(0.0, 1.0, 0.0)).normalized();
  for (int k = 0; k < 3; ++k) scene.map.At(10, 10, 1 + k) = static_cast<float>(edge_on[k]);
  scene.map.At(10, 10, 0) = 1.5f;
  const DenseMap fine = UpsamplePlaneMaps(scene.map, scene.coarse, scene.fine);
  for (int y = 8; y < 10; ++y) {
    for (int x = 6; x < 8; ++x) EXPECT_EQ(fine.At(x, y, 0), 0.0f) << x << "," << y;
  }
  for (int y = 20; y < 22; ++y) {
    for (int x = 20; x < 22; ++x) EXPECT_EQ(fine.At(x, y, 0), 1.5f) << x << "," << y;
  }
}

TEST(UpsamplePlaneMaps, SameSizeIsTheIdentityAndAWrongSizeIsRefused) {
  const PlaneScene scene;
  const DenseMap same = UpsamplePlaneMaps(scene.map, scene.coarse, scene.coarse);
  for (size_t i = 0; i < same.data.size(); ++i) ASSERT_NEAR(same.data[i], scene.map.data[i], 1e-5f * 2) << i;
  EXPECT_THROW(UpsamplePlaneMaps(scene.map, scene.fine, scene.fine), Error);
  EXPECT_THROW(UpsamplePlaneMaps(DenseMap(32, 24, 3), scene.coarse, scene.fine), Error);
}

}  // namespace
}  // namespace sdmvs
