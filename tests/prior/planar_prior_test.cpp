// BuildPlanarPrior on first-run maps made from one analytic plane: inside the reliable
// pixels' convex hull every pixel's prior depth must equal the plane's to 1e-4 relative (the
// triangles are fitted in double precision from exact vertex depths; only the float storage
// rounds) and its normal the plane's; outside the hull there must be none (without border
// anchors), and the border anchors must extend the exact plane to the whole image.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/mvs/planar_prior.h"

namespace sdmvs {
namespace {

struct AnalyticPlane {
  Camera camera;
  Eigen::Vector3d n;
  double offset = 0;  // n . X = offset
  AnalyticPlane() {
    camera.width = 160;
    camera.height = 120;
    camera.K << 150, 0, 80.4, 0, 152, 59.6, 0, 0, 1;
    n = Eigen::Vector3d(0.2, -0.3, -1).normalized();
    offset = n.dot(Eigen::Vector3d(0.1, 0.05, 1) * 4.0);
  }
  double Depth(double u, double v) const {
    const Eigen::Vector3d ray((u - camera.cx()) / camera.fx(), (v - camera.cy()) / camera.fy(), 1);
    return offset / n.dot(ray);
  }
  // Reliable (cost 0.05) pixels inside [margin, W - margin) x [margin, H - margin) except a
  // disc of radius 15 around (70, 55) with garbage depth and cost 2 (a "textureless" hole).
  PatchMatchOutput Run(int margin) const {
    const int W = camera.width, H = camera.height;
    PatchMatchOutput out;
    out.depth = DenseMap(W, H, 1);
    out.normal = DenseMap(W, H, 3);
    out.cost = DenseMap(W, H, 1);
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const bool hole = (x - 70) * (x - 70) + (y - 55) * (y - 55) < 15 * 15;
        const bool edge = x < margin || y < margin || x >= W - margin || y >= H - margin;
        const bool good = !hole && !edge;
        out.depth.At(x, y) = good ? static_cast<float>(Depth(x + 0.5, y + 0.5)) : 1.0f;
        for (int c = 0; c < 3; ++c) out.normal.At(x, y, c) = good ? static_cast<float>(n[c]) : (c == 2 ? -1.0f : 0.0f);
        out.cost.At(x, y) = good ? 0.05f : 2.0f;
      }
    }
    return out;
  }
};

TEST(PlanarPrior, AnalyticPlaneInsideTheHullNothingOutside) {
  const AnalyticPlane scene;
  PlanarPriorOptions options;
  options.border_spacing = 0;
  const PlanarPrior prior = BuildPlanarPrior(scene.Run(12), scene.camera, options);
  ASSERT_GE(prior.vertices.size(), 100u);
  EXPECT_EQ(prior.triangles_used, prior.triangles);  // one plane: nothing is inconsistent
  std::vector<cv::Point2f> points;
  for (const auto& v : prior.vertices) points.emplace_back(v.x() + 0.5f, v.y() + 0.5f);
  std::vector<cv::Point2f> hull;
  cv::convexHull(points, hull);
  int inside = 0, outside = 0, hole = 0;
  for (int y = 0; y < scene.camera.height; ++y) {
    for (int x = 0; x < scene.camera.width; ++x) {
      const double dist = cv::pointPolygonTest(hull, cv::Point2f(x + 0.5f, y + 0.5f), true);
      const float d = prior.map.At(x, y, 0);
      if (dist > 0.5) {
        ++inside;
        const double want = scene.Depth(x + 0.5, y + 0.5);
        ASSERT_GT(d, 0.0f) << "no prior inside the hull at " << x << "," << y;
        ASSERT_NEAR(d, want, 1e-4 * want) << x << "," << y;
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(prior.map.At(x, y, 1 + c), scene.n[c], 1e-3);  // float depths, vertices ~5 px apart
        if ((x - 70) * (x - 70) + (y - 55) * (y - 55) < 14 * 14) ++hole;
      } else if (dist < -0.5) {
        ++outside;
        ASSERT_EQ(d, 0.0f) << "prior outside the hull at " << x << "," << y;
      }
    }
  }
  EXPECT_GT(inside, 10000);
  EXPECT_GT(outside, 1000);
  EXPECT_GT(hole, 500);  // the textureless disc is covered
}

TEST(PlanarPrior, BorderAnchorsExtendThePlaneToTheImage) {
  const AnalyticPlane scene;
  const PlanarPrior prior = BuildPlanarPrior(scene.Run(12), scene.camera);
  for (int y = 0; y < scene.camera.height; ++y) {
    for (int x = 0; x < scene.camera.width; ++x) {
      const double want = scene.Depth(x + 0.5, y + 0.5);
      ASSERT_NEAR(prior.map.At(x, y, 0), want, 1e-4 * want) << x << "," << y;
    }
  }
  EXPECT_EQ(prior.pixels, static_cast<size_t>(scene.camera.width) * scene.camera.height);
}

TEST(PlanarPrior, InitialisationReplacesOnlyPoorPixelsWithAPrior) {
  const AnalyticPlane scene;
  const PatchMatchOutput run = scene.Run(12);
  const PlanarPrior prior = BuildPlanarPrior(run, scene.camera);
  DenseMap first(run.depth.width, run.depth.height, 5);
  std::copy(run.depth.data.begin(), run.depth.data.end(), first.Plane(0));
  std::copy(run.normal.data.begin(), run.normal.data.end(), first.Plane(1));
  std::copy(run.cost.data.begin(), run.cost.data.end(), first.Plane(4));
  const DenseMap init = PriorInitialisedMaps(first, prior, 0.8f);
  EXPECT_EQ(init.At(70, 55, 0), prior.map.At(70, 55, 0));  // hole: cost 2 -> prior
  EXPECT_EQ(init.At(70, 55, 4), 2.0f);                      // cost kept (recomputed by the run)
  EXPECT_EQ(init.At(40, 40, 0), first.At(40, 40, 0));       // good pixel kept
}

TEST(PlanarPrior, TooFewReliablePixelsGiveNoPrior) {
  const AnalyticPlane scene;
  PatchMatchOutput run = scene.Run(12);
  std::fill(run.cost.data.begin(), run.cost.data.end(), 0.5f);
  const PlanarPrior prior = BuildPlanarPrior(run, scene.camera);
  EXPECT_TRUE(prior.vertices.empty());
  EXPECT_EQ(prior.pixels, 0u);
  PatchMatchOutput wrong = scene.Run(12);
  wrong.cost = DenseMap(10, 10, 1);
  EXPECT_THROW(BuildPlanarPrior(wrong, scene.camera), Error);
}

}  // namespace
}  // namespace sdmvs
