// RemoveSupportPlane on clouds with a known support: a box standing on a disc, seen by a ring
// of cameras (removed: every disc point, also those raised to 8 mm away from the box; no box
// point, also not its lowest 6-11 mm over the footprint), by a forward-facing rig (found, kept
// under auto, removed under remove), with the box passing through the disc (kept: points on
// both sides) and with cameras on both sides of the disc (kept). On the shared scenes: the
// capture test holds for the Middlebury rings and fails for Art and Aloe.
#include "sdmvs/mvs/fusion/support_plane.h"

#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "sdmvs/core/error.h"
#include "sdmvs/io/workspace.h"
#include "test_support.h"

namespace sdmvs {
namespace {

// A camera at `centre` looking at `target`, image y pointing away from world +z.
Camera LookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target) {
  Camera c;
  c.width = 640;
  c.height = 480;
  c.K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
  const Eigen::Vector3d z = (target - centre).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  c.R.row(0) = x.transpose();
  c.R.row(1) = y.transpose();
  c.R.row(2) = z.transpose();
  c.t = -c.R * centre;
  return c;
}

Model Ring(int n, double radius, double height, const Eigen::Vector3d& target) {
  Model m;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    View v;
    v.name = "ring" + std::to_string(i);
    v.camera = LookAt({radius * std::cos(a), radius * std::sin(a), height}, target);
    m.views.push_back(v);
  }
  return m;
}

// Cameras on a line in front of the scene (Middlebury Art / Aloe style).
Model Line(int n, const Eigen::Vector3d& target) {
  Model m;
  for (int i = 0; i < n; ++i) {
    View v;
    v.name = "line" + std::to_string(i);
    v.camera = LookAt({-0.3 + 0.6 * i / (n - 1), -1.0, 0.5}, target);
    m.views.push_back(v);
  }
  return m;
}

// Deterministic offsets in [-a, a] (a hash of the index, no RNG state).
double Jitter(size_t i, double a) {
  uint64_t h = i * 0x9e3779b97f4a7c15ULL;
  h ^= h >> 31;
  h *= 0xbf58476d1ce4e5b9ULL;
  h ^= h >> 29;
  return a * (2.0 * static_cast<double>(h % 1000003) / 1000002.0 - 1.0);
}

struct Scene {
  PointCloud cloud;
  size_t disc = 0;  // the first `disc` points lie on the plane z = 0
};

// A disc of radius 0.5 at z = 0 (points within +-0.2 mm of it, a few at 8 mm) and a 0.2 x 0.2
// box on it from z = box_bottom to 0.3 (its four sides and top; normals outward; from 6 mm up
// when it stands on the disc: inside the inlier distance, above the band removed under it).
Scene BoxOnDisc(double box_bottom) {
  Scene s;
  const auto add = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
    s.cloud.points.push_back(p.cast<float>());
    s.cloud.normals.push_back(n.cast<float>());
    s.cloud.colors.push_back({static_cast<uint8_t>(s.cloud.points.size() % 251), 0, 0});
  };
  const double step = 0.004;
  for (double x = -0.5; x <= 0.5; x += step) {
    for (double y = -0.5; y <= 0.5; y += step) {
      if (x * x + y * y > 0.25) continue;
      if (std::abs(x) < 0.1 && std::abs(y) < 0.1) continue;  // under the box
      const size_t i = s.cloud.points.size();
      // Every 50th point far from the box 8 mm up: noise on the support, inside the 11 mm
      // inlier distance but above the 5.5 mm band removed under the object.
      const double z = (i % 50 == 0 && std::abs(x) > 0.3) ? 0.008 : Jitter(i, 0.0002);
      add({x, y, z}, Eigen::Vector3d(Jitter(i + 7, 0.05), Jitter(i + 11, 0.05), 1).normalized());
    }
  }
  s.disc = s.cloud.points.size();
  for (double u = -0.1; u <= 0.1; u += step / 2) {
    for (double z = box_bottom; z <= 0.3; z += step / 2) {
      if (box_bottom >= 0 && z < 0.006) continue;  // the removal band (5.5 mm here)
      add({u, -0.1, z}, -Eigen::Vector3d::UnitY());
      add({u, 0.1, z}, Eigen::Vector3d::UnitY());
      add({-0.1, u, z}, -Eigen::Vector3d::UnitX());
      add({0.1, u, z}, Eigen::Vector3d::UnitX());
    }
    for (double v = -0.1; v <= 0.1; v += step / 2) add({u, v, 0.3}, Eigen::Vector3d::UnitZ());
  }
  return s;
}

const Eigen::Vector3d kRoiMin(-0.55, -0.55, -0.1), kRoiMax(0.55, 0.55, 0.45);
const Eigen::Vector3d kCentre = 0.5 * (kRoiMin + kRoiMax);

TEST(SupportPlane, RingAroundABoxOnADiscRemovesTheDiscOnly) {
  Scene s = BoxOnDisc(0.0);
  const size_t total = s.cloud.points.size(), box = total - s.disc;
  const std::vector<std::array<uint8_t, 3>> box_colors(s.cloud.colors.begin() + s.disc, s.cloud.colors.end());
  const SupportPlane sp = RemoveSupportPlane(&s.cloud, Ring(12, 1.2, 0.8, kCentre), kRoiMin, kRoiMax, {});
  ASSERT_TRUE(sp.removed) << sp.reason;
  EXPECT_TRUE(sp.object_centric);
  EXPECT_TRUE(sp.found);
  // Fitted on ~50k disc points with +-0.2 mm noise: the normal to well under a degree, the
  // offset to a fraction of the noise.
  EXPECT_GT(sp.normal.dot(Eigen::Vector3d::UnitZ()), std::cos(0.2 * M_PI / 180)) << sp.normal.transpose();
  EXPECT_LT(std::abs(sp.offset), 5e-5);
  EXPECT_NEAR(sp.distance, 0.011, 1e-12);  // 1 % of the region's longest side 1.1
  EXPECT_EQ(sp.removed_points, s.disc);
  ASSERT_EQ(s.cloud.points.size(), box);
  EXPECT_EQ(s.cloud.normals.size(), box);
  // The box points kept, in order, with their colours.
  for (size_t i = 0; i < box; ++i) ASSERT_EQ(s.cloud.colors[i], box_colors[i]) << i;
}

TEST(SupportPlane, TheSameCloudGivesTheSamePlane) {
  Scene a = BoxOnDisc(0.0), b = BoxOnDisc(0.0);
  const Model ring = Ring(12, 1.2, 0.8, kCentre);
  const SupportPlane pa = RemoveSupportPlane(&a.cloud, ring, kRoiMin, kRoiMax, {});
  const SupportPlane pb = RemoveSupportPlane(&b.cloud, ring, kRoiMin, kRoiMax, {});
  EXPECT_EQ(pa.normal, pb.normal);
  EXPECT_EQ(pa.offset, pb.offset);
  EXPECT_EQ(a.cloud.points, b.cloud.points);
}

TEST(SupportPlane, AForwardFacingRigKeepsItUnderAutoAndRemovesItOnRequest) {
  const Model line = Line(7, kCentre);
  Scene s = BoxOnDisc(0.0);
  const size_t total = s.cloud.points.size();
  const SupportPlane kept = RemoveSupportPlane(&s.cloud, line, kRoiMin, kRoiMax, {});
  EXPECT_TRUE(kept.found) << kept.reason;
  EXPECT_FALSE(kept.object_centric);
  EXPECT_FALSE(kept.removed);
  EXPECT_NE(kept.reason.find("do not surround"), std::string::npos) << kept.reason;
  EXPECT_EQ(s.cloud.points.size(), total);

  SupportPlaneOptions remove;
  remove.mode = "remove";
  const SupportPlane removed = RemoveSupportPlane(&s.cloud, line, kRoiMin, kRoiMax, remove);
  EXPECT_TRUE(removed.removed) << removed.reason;
  EXPECT_EQ(removed.removed_points, s.disc);
}

TEST(SupportPlane, KeepNeverRemoves) {
  Scene s = BoxOnDisc(0.0);
  const size_t total = s.cloud.points.size();
  SupportPlaneOptions keep;
  keep.mode = "keep";
  const SupportPlane sp = RemoveSupportPlane(&s.cloud, Ring(12, 1.2, 0.8, kCentre), kRoiMin, kRoiMax, keep);
  EXPECT_FALSE(sp.removed);
  EXPECT_EQ(s.cloud.points.size(), total);
}

TEST(SupportPlane, APlaneWithTheObjectOnBothSidesIsNoSupport) {
  // The box goes 0.3 below the disc: 40 % of the off-plane points lie under it.
  Scene s = BoxOnDisc(-0.3);
  const size_t total = s.cloud.points.size();
  SupportPlaneOptions remove;
  remove.mode = "remove";
  const SupportPlane sp = RemoveSupportPlane(&s.cloud, Ring(12, 1.2, 0.8, kCentre), kRoiMin, kRoiMax, remove);
  EXPECT_FALSE(sp.found);
  EXPECT_FALSE(sp.removed);
  EXPECT_EQ(s.cloud.points.size(), total);
}

TEST(SupportPlane, CamerasOnBothSidesMeanNoSupport) {
  Scene s = BoxOnDisc(0.0);
  const size_t total = s.cloud.points.size();
  Model cameras = Ring(6, 1.2, 0.8, kCentre);
  const Model under = Ring(6, 1.2, -0.8, kCentre);
  cameras.views.insert(cameras.views.end(), under.views.begin(), under.views.end());
  SupportPlaneOptions remove;
  remove.mode = "remove";
  const SupportPlane sp = RemoveSupportPlane(&s.cloud, cameras, kRoiMin, kRoiMax, remove);
  EXPECT_FALSE(sp.removed);
  EXPECT_NE(sp.reason.find("every camera on one side"), std::string::npos) << sp.reason;
  EXPECT_EQ(s.cloud.points.size(), total);
}

TEST(SupportPlane, CloudsWithoutNormalsAreLeftAlone) {
  Scene s = BoxOnDisc(0.0);
  s.cloud.normals.clear();
  const size_t total = s.cloud.points.size();
  const SupportPlane sp = RemoveSupportPlane(&s.cloud, Ring(12, 1.2, 0.8, kCentre), kRoiMin, kRoiMax, {});
  EXPECT_FALSE(sp.removed);
  EXPECT_EQ(s.cloud.points.size(), total);
}

TEST(SupportPlane, BadModeNamesTheFlag) {
  SupportPlaneOptions o;
  o.mode = "floor";
  try {
    o.Check();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--support_plane"), std::string::npos) << e.what();
  }
  WorkspaceOptions w;
  w.support_plane = "floor";
  EXPECT_THROW(w.Check(), Error);
}

// The capture test on the shared scenes, about each world axis (the rings' supports are
// y-planes): rings pass about their axis only, the forward-facing Middlebury 2005/2006 rigs
// about none.
TEST(SupportPlane, CaptureTestOnTheSharedScenes) {
  const std::string data = test::SharedDataDir();
  SDMVS_SKIP_IF_MISSING(data.empty(), "../shared/data is absent");
  struct Case {
    const char* scene;
    bool ring;
  };
  for (const Case& c : {Case{"middlebury_templeSparseRing", true}, Case{"middlebury_dinoSparseRing", true},
                        Case{"robovision_walnut_2016_10_24__17_43_17", true},
                        Case{"middlebury2005_Art_halfsize", false}, Case{"middlebury2006_Aloe_halfsize", false}}) {
    const Workspace ws = LoadWorkspace(data + "/" + c.scene, WorkspaceOptions());
    ASSERT_TRUE(ws.has_roi) << c.scene;
    const Eigen::Vector3d centre = 0.5 * (ws.roi_min + ws.roi_max);
    SupportPlaneOptions o;
    for (int axis = 0; axis < 3; ++axis) {
      std::string why;
      const bool centric = ObjectCentricCapture(ws.model, centre, Eigen::Vector3d::Unit(axis), o, &why);
      EXPECT_EQ(centric, c.ring && axis == 1) << c.scene << " axis " << axis << ": " << why;
    }
  }
}

}  // namespace
}  // namespace sdmvs
