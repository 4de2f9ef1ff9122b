// BuildPlanarPrior on first-run maps made from one analytic plane: inside the reliable
// pixels' convex hull every pixel's prior depth must equal the plane's to 1e-4 relative (the
// triangles are fitted in double precision from exact vertex depths; only the float storage
// rounds) and its normal the plane's; outside the hull there must be none (without border
// anchors), and the border anchors must extend the exact plane to the whole image.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/mvs/prior/planar_prior.h"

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

// Two instances side by side, plane A left of x = 80 and plane B (15 % nearer, tilted the other
// way) right of it, with a textureless disc across the boundary. Triangles across the
// boundary span a depth edge: without labels most of the disc gets no prior; with labels each
// instance's own vertices cover their part of the disc with its plane.
TEST(PlanarPrior, InstanceLabelsKeepEachInstanceOnItsOwnPlane) {
  const AnalyticPlane a;
  AnalyticPlane b;
  b.n = Eigen::Vector3d(-0.25, 0.1, -1).normalized();
  b.offset = b.n.dot(Eigen::Vector3d(0.1, 0.05, 1) * 3.4);
  const int W = a.camera.width, H = a.camera.height, split = 80;
  const auto in_disc = [](int x, int y) { return (x - 84) * (x - 84) + (y - 60) * (y - 60) < 15 * 15; };
  PatchMatchOutput run = a.Run(0);
  LabelMap labels;
  labels.width = W;
  labels.height = H;
  labels.labels.assign(static_cast<size_t>(W) * H, 1);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const bool right = x >= split;
      const AnalyticPlane& plane = right ? b : a;
      labels.labels[static_cast<size_t>(y) * W + x] = right ? 2 : 1;
      const bool good = !in_disc(x, y);
      run.depth.At(x, y) = good ? static_cast<float>(plane.Depth(x + 0.5, y + 0.5)) : 1.0f;
      for (int c = 0; c < 3; ++c) run.normal.At(x, y, c) = good ? static_cast<float>(plane.n[c]) : (c == 2 ? -1.0f : 0.0f);
      run.cost.At(x, y) = good ? 0.05f : 2.0f;
    }
  }
  // Disc pixels with their own instance's plane, and pixels anywhere with the other's.
  const auto score = [&](const PlanarPrior& prior, int* own_disc, int* wrong) {
    *own_disc = *wrong = 0;
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const float d = prior.map.At(x, y, 0);
        if (!(d > 0)) continue;
        const double want = (x >= split ? b : a).Depth(x + 0.5, y + 0.5);
        const bool own = std::abs(d - want) <= 1e-4 * want;
        *own_disc += own && in_disc(x, y);
        *wrong += !own;
      }
    }
  };
  int disc = 0;
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) disc += in_disc(x, y);
  }
  int with = 0, with_wrong = 0, without = 0, without_wrong = 0;
  score(BuildPlanarPrior(run, a.camera, PlanarPriorOptions(), &labels), &with, &with_wrong);
  score(BuildPlanarPrior(run, a.camera), &without, &without_wrong);
  std::printf("disc pixels %d: on their own plane %d with labels, %d without; pixels on the other "
              "instance's plane %d with labels, %d without\n", disc, with, without, with_wrong, without_wrong);
  // Measured: 589 of 697 with labels, 87 without. The rest of the disc lies in A right of A's
  // last vertex column (a cell's vertex is its first cheapest pixel, here its left column), so
  // only the all-vertex triangulation reaches it, as it reaches the 97 reliable pixels there
  // that get B's plane either way (a triangle across the edge passes the 5 % vertex test
  // where the two planes are close).
  EXPECT_GT(with, disc * 8 / 10);
  EXPECT_LT(without, disc / 4);
  EXPECT_LE(with_wrong, without_wrong);
  LabelMap small = labels;
  small.width = 10;
  EXPECT_THROW(BuildPlanarPrior(run, a.camera, PlanarPriorOptions(), &small), Error);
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
