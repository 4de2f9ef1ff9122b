// CountAgreeingSources on exact depth maps of one plane seen by a reference and three sources:
// every pixel whose point a source sees agrees (count = the sources that see it, checked
// against a direct projection); a source whose map is 2 % too deep agrees only under a looser
// depth test; a pixel without depth and a source without a map count nothing; a map of the
// wrong size is an error.
#include "sdmvs/mvs/depth/source_agreement.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

const Eigen::Vector3d kNormal = Eigen::Vector3d(0.1, -0.2, 1).normalized();
constexpr double kOffset = 5.0;  // plane kNormal . X = kOffset

Camera CameraAt(const Eigen::Vector3d& centre, double yaw) {
  Camera c;
  c.width = 80;
  c.height = 60;
  c.K << 70, 0, 40, 0, 70, 30, 0, 0, 1;
  c.R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
  c.t = -c.R * centre;
  return c;
}

// Camera-z depth of the plane along each pixel's ray.
DenseMap PlaneDepth(const Camera& c, double scale = 1.0) {
  DenseMap map(c.width, c.height, 1);
  const Eigen::Vector3d C = c.Center();
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) {
      const Eigen::Vector3d ray = c.K.inverse() * Eigen::Vector3d(x + 0.5, y + 0.5, 1);
      const Eigen::Vector3d dir = c.R.transpose() * ray;
      const double s = (kOffset - kNormal.dot(C)) / kNormal.dot(dir);
      map.At(x, y) = static_cast<float>(s * ray.z() * scale);
    }
  }
  return map;
}

bool Sees(const Camera& c, const Eigen::Vector3d& X) {
  const Eigen::Vector3d p = c.K * (c.R * X + c.t);
  if (!(p.z() > 0)) return false;
  const double u = p.x() / p.z(), v = p.y() / p.z();
  return u >= 0 && v >= 0 && u < c.width && v < c.height;
}

struct Rig {
  Camera ref = CameraAt({0, 0, 0}, 0.0);
  std::vector<Camera> cameras = {CameraAt({0.6, 0, 0}, -0.08), CameraAt({-0.6, 0.1, 0}, 0.1),
                                 CameraAt({0, 0.5, 0.2}, 0.0)};
  std::vector<DenseMap> maps;
  Rig() {
    for (const Camera& c : cameras) maps.push_back(PlaneDepth(c));
  }
  std::vector<PatchMatchView> Views() const {
    std::vector<PatchMatchView> views(cameras.size());
    for (size_t i = 0; i < cameras.size(); ++i) {
      views[i].camera = cameras[i];
      views[i].depth = &maps[i];
    }
    return views;
  }
};

TEST(SourceAgreement, ExactMapsAgreeWhereverASourceSeesThePoint) {
  const Rig rig;
  const DenseMap depth = PlaneDepth(rig.ref);
  const std::vector<uint8_t> count = CountAgreeingSources(depth, rig.ref, rig.Views(), 1.0, 0.01);
  ASSERT_EQ(count.size(), depth.data.size());
  int partial = 0;
  for (int y = 0; y < depth.height; ++y) {
    for (int x = 0; x < depth.width; ++x) {
      const Eigen::Vector3d ray = rig.ref.K.inverse() * Eigen::Vector3d(x + 0.5, y + 0.5, 1);
      const Eigen::Vector3d X = rig.ref.R.transpose() * (ray * depth.At(x, y) - rig.ref.t);
      int sees = 0;
      for (const Camera& c : rig.cameras) sees += Sees(c, X);
      // A point within a pixel of a source's border may land just outside after rounding.
      ASSERT_LE(std::abs(count[y * depth.width + x] - sees), 1) << x << "," << y;
      partial += sees < 3;
    }
  }
  EXPECT_GT(partial, 100);  // the sources do not all see everything: the count is not constant
  EXPECT_EQ(count[30 * depth.width + 40], 3);
}

TEST(SourceAgreement, ADeeperSourceAgreesOnlyUnderALooserDepthTest) {
  Rig rig;
  rig.maps[1] = PlaneDepth(rig.cameras[1], 1.02);
  const DenseMap depth = PlaneDepth(rig.ref);
  const size_t centre = 30 * depth.width + 40;
  EXPECT_EQ(CountAgreeingSources(depth, rig.ref, rig.Views(), 1.0, 0.01)[centre], 2);
  // 2 % deeper in the source moves its point off the ray too, so the reprojection test needs
  // room as well (~1.2 px here).
  EXPECT_EQ(CountAgreeingSources(depth, rig.ref, rig.Views(), 3.0, 0.03)[centre], 3);
}

TEST(SourceAgreement, MissingDepthsAndMapsCountNothing) {
  const Rig rig;
  DenseMap depth = PlaneDepth(rig.ref);
  depth.At(40, 30) = 0.0f;
  std::vector<PatchMatchView> views = rig.Views();
  views[0].depth = nullptr;
  const std::vector<uint8_t> count = CountAgreeingSources(depth, rig.ref, views, 1.0, 0.01);
  EXPECT_EQ(count[30 * depth.width + 40], 0);
  EXPECT_EQ(count[30 * depth.width + 41], 2);
}

TEST(SourceAgreement, MapsOfTheWrongSizeAreErrors) {
  const Rig rig;
  const DenseMap small(10, 10, 1);
  EXPECT_THROW(CountAgreeingSources(small, rig.ref, rig.Views(), 1.0, 0.01), Error);
  std::vector<PatchMatchView> views = rig.Views();
  views[2].depth = &small;
  EXPECT_THROW(CountAgreeingSources(PlaneDepth(rig.ref), rig.ref, views, 1.0, 0.01), Error);
}

}  // namespace
}  // namespace sdmvs
