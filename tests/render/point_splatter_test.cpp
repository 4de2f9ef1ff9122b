// The CPU point splatter against cases worked out by hand: where a plane of points lands, which
// of two overlapping layers wins, how large the automatic point size makes each point, and
// where FitCameraToCloud puts a cloud in the frame.
#include <gtest/gtest.h>

#include <cmath>

#include "sdmvs/core/error.h"
#include "sdmvs/render/point_splatter.h"

namespace sdmvs {
namespace {

// 100x80, f = 100, principal point at the centre, at the origin looking down +z.
Camera FrontCamera() {
  Camera camera;
  camera.width = 100;
  camera.height = 80;
  camera.K << 100, 0, 50, 0, 100, 40, 0, 0, 1;
  return camera;
}

// A square grid of points in the plane z = depth, x and y in [lo, hi], `step` apart.
void AddGrid(PointCloud* cloud, double lo, double hi, double step, double depth,
             std::array<uint8_t, 3> color) {
  for (double y = lo; y <= hi + 1e-9; y += step) {
    for (double x = lo; x <= hi + 1e-9; x += step) {
      cloud->points.emplace_back(x, y, depth);
      cloud->colors.push_back(color);
    }
  }
}

std::array<uint8_t, 3> Pixel(const SplatImage& image, int x, int y) {
  const uint8_t* p = &image.rgb[3 * (static_cast<size_t>(y) * image.width + x)];
  return {p[0], p[1], p[2]};
}

TEST(PointSplatter, APlaneCoversExactlyItsProjection) {
  // x, y in [-0.5, 0.49] at z = 5 project to [40, 59.8] x [30, 49.8]; points 0.01 apart are
  // 0.2 px apart, so the auto size is 1 px and pixels [40, 60) x [30, 50) are covered.
  PointCloud cloud;
  AddGrid(&cloud, -0.5, 0.495, 0.01, 5.0, {200, 30, 30});
  SplatOptions options;
  const SplatImage image = SplatPoints(cloud, FrontCamera(), options);
  EXPECT_NEAR(image.spacing, 0.01, 1e-6);
  EXPECT_EQ(image.points_drawn, cloud.points.size());
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const bool inside = x >= 40 && x < 60 && y >= 30 && y < 50;
      const std::array<uint8_t, 3> expected =
          inside ? std::array<uint8_t, 3>{200, 30, 30} : options.background;
      ASSERT_EQ(Pixel(image, x, y), expected) << x << "," << y;
    }
  }
  EXPECT_NEAR(image.Coverage(options.background), 400.0 / 8000.0, 1e-12);
}

TEST(PointSplatter, NearerPointsHideFartherOnesWhateverTheOrder) {
  // A blue layer at z = 4 in front of a red one at z = 8, listed first and last.
  for (bool near_first : {true, false}) {
    PointCloud near_layer, far_layer, cloud;
    AddGrid(&near_layer, -0.2, 0.2, 0.01, 4.0, {0, 0, 255});
    AddGrid(&far_layer, -0.8, 0.8, 0.02, 8.0, {255, 0, 0});
    for (const PointCloud* part : near_first ? std::vector<const PointCloud*>{&near_layer, &far_layer}
                                             : std::vector<const PointCloud*>{&far_layer, &near_layer}) {
      cloud.points.insert(cloud.points.end(), part->points.begin(), part->points.end());
      cloud.colors.insert(cloud.colors.end(), part->colors.begin(), part->colors.end());
    }
    const SplatImage image = SplatPoints(cloud, FrontCamera(), SplatOptions());
    // The near layer spans [45, 55) x [35, 45); the far one [40, 60) x [30, 50).
    EXPECT_EQ(Pixel(image, 50, 40), (std::array<uint8_t, 3>{0, 0, 255})) << near_first;
    EXPECT_EQ(Pixel(image, 42, 32), (std::array<uint8_t, 3>{255, 0, 0})) << near_first;
    EXPECT_EQ(Pixel(image, 5, 5), SplatOptions().background) << near_first;
  }
}

TEST(PointSplatter, AutoSizeCoversTheSpacingFootprint) {
  // Points 0.1 apart at z = 5: 2 px apart, so each point is a 3 px square (1.5 x 2, rounded
  // up) and the grid renders closed; a fixed 1 px size leaves 3 of 4 pixels empty.
  PointCloud cloud;
  AddGrid(&cloud, -0.5, 0.5, 0.1, 5.0, {10, 200, 10});
  SplatOptions options;
  const SplatImage closed = SplatPoints(cloud, FrontCamera(), options);
  for (int y = 32; y < 48; ++y) {
    for (int x = 42; x < 58; ++x) {
      ASSERT_EQ(Pixel(closed, x, y), (std::array<uint8_t, 3>{10, 200, 10})) << x << "," << y;
    }
  }
  options.point_size = 1;
  const SplatImage sparse = SplatPoints(cloud, FrontCamera(), options);
  EXPECT_NEAR(sparse.Coverage(options.background), 121.0 / 8000.0, 1e-12);  // 11 x 11 points
  // Points behind the camera or outside the frame are not drawn.
  cloud.points.emplace_back(0, 0, -1);
  cloud.points.emplace_back(100, 0, 5);
  cloud.colors.push_back({0, 0, 0});
  cloud.colors.push_back({0, 0, 0});
  EXPECT_EQ(SplatPoints(cloud, FrontCamera(), options).points_drawn, 121u);
}

TEST(PointSplatter, FitPutsTheCloudInsideTheMargins) {
  // A 2 x 1 grid off-centre: the fitted camera keeps the pose and frames it.
  PointCloud cloud;
  for (double y = 0.5; y <= 1.5 + 1e-9; y += 0.01) {
    for (double x = 1.0; x <= 3.0 + 1e-9; x += 0.01) {
      cloud.points.emplace_back(x, y, 10.0);
    }
  }
  const Camera fitted = FitCameraToCloud(FrontCamera(), cloud, 200, 200, 0.1);
  EXPECT_EQ(fitted.width, 200);
  EXPECT_TRUE(fitted.R.isApprox(FrontCamera().R));
  // The x span (0.2 in normalised coordinates, 1st..99th percentile 0.196) limits: the
  // cloud spans 80 % of the width, centred.
  double x_lo = 1e9, x_hi = -1e9, y_lo = 1e9, y_hi = -1e9;
  for (const Eigen::Vector3f& p : cloud.points) {
    const Eigen::Vector2d uv = fitted.Project(p.cast<double>());
    x_lo = std::min(x_lo, uv.x());
    x_hi = std::max(x_hi, uv.x());
    y_lo = std::min(y_lo, uv.y());
    y_hi = std::max(y_hi, uv.y());
  }
  EXPECT_NEAR(0.5 * (x_lo + x_hi), 100, 0.5);
  EXPECT_NEAR(0.5 * (y_lo + y_hi), 100, 0.5);
  EXPECT_NEAR(x_hi - x_lo, 160 / 0.98, 1.0);  // the percentiles cut 1 % at each end
  EXPECT_LT(y_hi - y_lo, 100);
  EXPECT_THROW(FitCameraToCloud(FrontCamera(), PointCloud(), 10, 10), Error);
}

TEST(PointSplatter, PngRoundTripAndBadOptions) {
  PointCloud cloud;
  AddGrid(&cloud, -0.5, 0.5, 0.01, 5.0, {1, 2, 3});
  const SplatImage image = SplatPoints(cloud, FrontCamera(), SplatOptions());
  const std::vector<uint8_t> png = EncodeRgbPng(image.width, image.height, image.rgb);
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png[1], 'P');
  EXPECT_EQ(png[2], 'N');
  EXPECT_EQ(png[3], 'G');
  SplatOptions bad;
  bad.max_point_size = 0;
  EXPECT_THROW(SplatPoints(cloud, FrontCamera(), bad), Error);
  EXPECT_THROW(EncodeRgbPng(2, 2, std::vector<uint8_t>(5)), Error);
}

}  // namespace
}  // namespace sdmvs
