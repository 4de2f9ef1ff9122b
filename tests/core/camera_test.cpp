// Camera projection, unprojection, resizing and validity checks against hand-computed values.
#include "sdmvs/core/camera.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

Camera MakeTestCamera() {
  Camera c;
  c.width = 640;
  c.height = 480;
  c.K << 500, 0, 320, 0, 400, 240, 0, 0, 1;
  // 90 degrees about +z: x_cam = (-y, x, z) of the world point, then shifted by t.
  c.R << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  c.t = Eigen::Vector3d(1, 2, 3);
  return c;
}

TEST(Camera, ProjectMatchesHandComputation) {
  const Camera c = MakeTestCamera();
  // X = (1, 1, 1): R X = (-1, 1, 1); + t = (0, 3, 4); u = 500*0/4 + 320, v = 400*3/4 + 240.
  double depth = 0;
  const Eigen::Vector2d uv = c.Project(Eigen::Vector3d(1, 1, 1), &depth);
  EXPECT_DOUBLE_EQ(depth, 4.0);
  EXPECT_DOUBLE_EQ(uv.x(), 320.0);
  EXPECT_DOUBLE_EQ(uv.y(), 540.0);
  // Centre = -R^T t: R^T = [[0,1,0],[-1,0,0],[0,0,1]], R^T t = (2, -1, 3).
  EXPECT_TRUE(c.Center().isApprox(Eigen::Vector3d(-2, 1, -3)));
  EXPECT_NEAR(c.ToCamera(c.Center()).norm(), 0.0, 1e-15);
}

TEST(Camera, UnprojectInvertsProject) {
  const Camera c = MakeTestCamera();
  // Pixel (320 + 500*0.5, 240 + 400*(-0.25)) at depth 2 is camera point (1, -0.5, 2).
  const Eigen::Vector3d X = c.Unproject(Eigen::Vector2d(570, 140), 2.0);
  const Eigen::Vector3d expected = c.R.transpose() * (Eigen::Vector3d(1, -0.5, 2) - c.t);
  EXPECT_NEAR((X - expected).norm(), 0.0, 1e-12);
  double depth = 0;
  const Eigen::Vector2d uv = c.Project(X, &depth);
  EXPECT_NEAR(uv.x(), 570, 1e-9);
  EXPECT_NEAR(uv.y(), 140, 1e-9);
  EXPECT_NEAR(depth, 2.0, 1e-12);
}

TEST(Camera, ResizedScalesContinuousCoordinates) {
  const Camera c = MakeTestCamera();
  const Camera half = c.Resized(320, 240);
  EXPECT_EQ(half.width, 320);
  EXPECT_EQ(half.height, 240);
  EXPECT_DOUBLE_EQ(half.fx(), 250);
  EXPECT_DOUBLE_EQ(half.fy(), 200);
  EXPECT_DOUBLE_EQ(half.cx(), 160);
  EXPECT_DOUBLE_EQ(half.cy(), 120);
  // A world point lands at exactly half the continuous coordinates (pixel centres at +0.5).
  const Eigen::Vector3d X(0.3, -0.2, 1.5);
  EXPECT_TRUE((half.Project(X) - 0.5 * c.Project(X)).norm() < 1e-9);
  EXPECT_TRUE(half.R == c.R && half.t == c.t);
  EXPECT_THROW(c.Resized(0, 10), Error);
}

TEST(Camera, CheckAcceptsValidCamera) {
  EXPECT_NO_THROW(MakeTestCamera().Check("test camera"));
  Camera c = MakeTestCamera();
  c.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_NO_THROW(c.Check("test camera"));
}

void ExpectCheckFails(const Camera& c, const std::string& fragment) {
  try {
    c.Check("camera 7 in cams.txt");
    FAIL() << "Check accepted a bad camera (" << fragment << ")";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("camera 7 in cams.txt"), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(Camera, CheckRejectsBadCameras) {
  Camera c = MakeTestCamera();
  c.K(0, 0) = 0;
  ExpectCheckFails(c, "focal");
  c = MakeTestCamera();
  c.K(1, 1) = -5;
  ExpectCheckFails(c, "focal");
  c = MakeTestCamera();
  c.K(0, 0) = std::numeric_limits<double>::quiet_NaN();
  ExpectCheckFails(c, "focal");
  c = MakeTestCamera();
  c.K(1, 1) = std::numeric_limits<double>::infinity();
  ExpectCheckFails(c, "focal");
  c = MakeTestCamera();
  c.width = 0;
  ExpectCheckFails(c, "size");
  c = MakeTestCamera();
  c.height = -1;
  ExpectCheckFails(c, "size");
  c = MakeTestCamera();
  c.R(0, 0) += 1e-5;  // no longer orthonormal
  ExpectCheckFails(c, "rotation");
  c = MakeTestCamera();
  c.R.row(2) *= -1;  // orthonormal, det -1: a reflection
  ExpectCheckFails(c, "rotation");
  c = MakeTestCamera();
  c.R(0, 0) += 1e-8;  // within the 1e-6 tolerance
  EXPECT_NO_THROW(c.Check("camera"));
}

}  // namespace
}  // namespace sdmvs
