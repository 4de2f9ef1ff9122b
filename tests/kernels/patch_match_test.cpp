// PatchMatch end to end on a scene rendered in the test with exact ground truth: a slanted,
// procedurally textured plane seen by a reference and three source cameras. Checks the share
// of pixels whose depth is within 1 % of the truth after the photometric pass and after a
// geometric pass, normal accuracy, and that the same seed gives bit-identical maps while a
// different seed does not.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>

#include <Eigen/Geometry>

#include "sdmvs/core/error.h"
#include "sdmvs/mvs/depth/patch_match.h"
#include "test_support.h"

namespace sdmvs {
namespace {

constexpr int kW = 96, kH = 72;

// Plane n.X + d = 0 in world coordinates (the reference camera frame is the world frame).
const Eigen::Vector3d kNormal = Eigen::Vector3d(0.25, -0.1, -1.0).normalized();
const double kPlaneD = 5.0;  // distance of the plane from the origin

double Hash(int i, int j, int seed) {
  uint32_t h = static_cast<uint32_t>(i) * 374761393u + static_cast<uint32_t>(j) * 668265263u +
               static_cast<uint32_t>(seed) * 2246822519u;
  h = (h ^ (h >> 13)) * 1274126177u;
  return static_cast<double>((h ^ (h >> 16)) & 0xffffff) / 16777215.0;
}

double ValueNoise(double x, double y, double cell, int seed) {
  const double fx = x / cell, fy = y / cell;
  const int ix = static_cast<int>(std::floor(fx)), iy = static_cast<int>(std::floor(fy));
  const double ax = fx - ix, ay = fy - iy;
  const double a = Hash(ix, iy, seed), b = Hash(ix + 1, iy, seed);
  const double c = Hash(ix, iy + 1, seed), d = Hash(ix + 1, iy + 1, seed);
  return (a * (1 - ax) + b * ax) * (1 - ay) + (c * (1 - ax) + d * ax) * ay;
}

// Albedo on the plane, a function of the 3-D point, so every view sees the same surface.
double Texture(const Eigen::Vector3d& X) {
  return 40 + 140 * ValueNoise(X.x(), X.y(), 0.09, 1) + 60 * ValueNoise(X.x(), X.y(), 0.3, 2);
}

Camera MakeCamera(const Eigen::Vector3d& centre, double yaw) {
  Camera c;
  c.width = kW;
  c.height = kH;
  c.K << 90, 0, 48.2, 0, 90, 35.7, 0, 0, 1;
  c.R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
  c.t = -c.R * centre;
  return c;
}

// Ray cast per pixel with 3x3 supersampling; returns gray image and the exact centre depth.
void Render(const Camera& cam, std::vector<float>* gray, std::vector<float>* depth) {
  gray->assign(kW * kH, 0);
  depth->assign(kW * kH, 0);
  const Eigen::Vector3d C = cam.Center();
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      double acc = 0;
      for (int sy = 0; sy < 3; ++sy) {
        for (int sx = 0; sx < 3; ++sx) {
          const Eigen::Vector2d uv(x + (sx + 0.5) / 3, y + (sy + 0.5) / 3);
          const Eigen::Vector3d dir = cam.R.transpose() * cam.K.inverse() * Eigen::Vector3d(uv.x(), uv.y(), 1);
          const double s = -(kNormal.dot(C) + kPlaneD) / kNormal.dot(dir);
          acc += Texture(C + s * dir);
        }
      }
      (*gray)[y * kW + x] = static_cast<float>(acc / 9);
      const Eigen::Vector3d dir = cam.R.transpose() * cam.K.inverse() * Eigen::Vector3d(x + 0.5, y + 0.5, 1);
      const double s = -(kNormal.dot(C) + kPlaneD) / kNormal.dot(dir);
      (*depth)[y * kW + x] = static_cast<float>(cam.ToCamera(C + s * dir).z());
    }
  }
}

struct Scene {
  std::vector<Camera> cams;
  std::vector<std::vector<float>> gray, depth;
  Scene() {
    cams = {MakeCamera({0, 0, 0}, 0), MakeCamera({0.5, 0, 0}, -0.05), MakeCamera({-0.5, 0.1, 0}, 0.05),
            MakeCamera({0.1, 0.45, 0.1}, 0.0)};
    gray.resize(cams.size());
    depth.resize(cams.size());
    for (size_t i = 0; i < cams.size(); ++i) Render(cams[i], &gray[i], &depth[i]);
  }
  PatchMatchInput Input(int ref) const {
    PatchMatchInput in;
    in.view_id = ref;
    in.ref = {cams[ref], gray[ref].data(), nullptr};
    for (int s = 0; s < static_cast<int>(cams.size()); ++s) {
      if (s != ref) in.sources.push_back({cams[s], gray[s].data(), nullptr});
    }
    in.depth_min = 3.0;
    in.depth_max = 9.0;
    return in;
  }
};

// Share of interior pixels (5 px margin) within `tol` relative depth error.
double ShareWithin(const DenseMap& depth, const std::vector<float>& gt, double tol) {
  int good = 0, total = 0;
  for (int y = 5; y < kH - 5; ++y) {
    for (int x = 5; x < kW - 5; ++x) {
      ++total;
      const double e = std::fabs(depth.At(x, y) - gt[y * kW + x]) / gt[y * kW + x];
      good += e < tol;
    }
  }
  return static_cast<double>(good) / total;
}

PatchMatchOptions FastOptions() {
  PatchMatchOptions o;
  o.num_iterations = 3;
  o.seed = 7;
  return o;
}

TEST(PatchMatch, RecoversSlantedPlaneWithinOnePercent) {
  const auto devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  const Scene scene;
  for (const DeviceInfo& device : devices) {
    PatchMatch pm(device, FastOptions());
    std::vector<PatchMatchOutput> photometric;
    for (int v = 0; v < 4; ++v) photometric.push_back(pm.Run(scene.Input(v)));
    const double share = ShareWithin(photometric[0].depth, scene.depth[0], 0.01);
    EXPECT_GE(share, 0.95) << device.Id() << " photometric";
    // Normals: the plane normal in the reference frame (= world frame here).
    int good_normals = 0, total = 0;
    for (int y = 5; y < kH - 5; ++y) {
      for (int x = 5; x < kW - 5; ++x) {
        const Eigen::Vector3d n(photometric[0].normal.At(x, y, 0), photometric[0].normal.At(x, y, 1),
                                photometric[0].normal.At(x, y, 2));
        good_normals += n.dot(kNormal) > std::cos(10.0 * M_PI / 180.0);
        ++total;
      }
    }
    EXPECT_GE(static_cast<double>(good_normals) / total, 0.9) << device.Id();
    EXPECT_GT(photometric[0].evaluations, 0.0);

    // Geometric pass for the reference, reading the sources' photometric depth.
    PatchMatchInput geo = scene.Input(0);
    geo.geometric = true;
    geo.pass = 1;
    DenseMap init(kW, kH, 5);
    std::copy(photometric[0].depth.data.begin(), photometric[0].depth.data.end(), init.Plane(0));
    std::copy(photometric[0].normal.data.begin(), photometric[0].normal.data.end(), init.Plane(1));
    geo.init = &init;
    for (int s = 0; s < 3; ++s) geo.sources[s].depth = &photometric[s + 1].depth;
    PatchMatchOptions go = FastOptions();
    PatchMatch gpm(device, go);
    const PatchMatchOutput g = gpm.Run(geo);
    const double gshare = ShareWithin(g.depth, scene.depth[0], 0.01);
    EXPECT_GE(gshare, 0.97) << device.Id() << " geometric";
    EXPECT_GE(gshare + 0.01, share) << "the geometric pass must not lose accuracy";
    std::printf("[%s] within 1%%: photometric %.4f, geometric %.4f\n", device.Id().c_str(), share, gshare);
  }
}

// Every method variant of the ablation switches must still recover the textured plane.
TEST(PatchMatch, EveryVariantRecoversThePlane) {
  const auto devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  const Scene scene;
  LabelMap labels;  // two instances split by a vertical line: exercises the deformation
  labels.width = kW;
  labels.height = kH;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) labels.labels.push_back(x < kW / 3 ? 1 : 2);
  struct Variant {
    const char* name;
    std::function<void(PatchMatchOptions*)> set;
    double min_share = 0.95;  // measured 2026-12-12: 0.9994 .. 1.0000, "refine none" 0.83
  };
  const std::vector<Variant> variants = {
      {"refine none", [](PatchMatchOptions* o) { o->refine = "none"; }, 0.75},
      {"refine gipuma", [](PatchMatchOptions* o) { o->refine = "gipuma"; }},
      {"refine spherical", [](PatchMatchOptions* o) { o->refine = "spherical"; }},
      {"balanced domains", [](PatchMatchOptions* o) { o->domain_search = "balanced"; }},
      {"serial domains", [](PatchMatchOptions* o) { o->domain_search = "serial"; }},
      {"full SD-MVS", [](PatchMatchOptions* o) {
         o->cost_patch = "deformed";
         o->cost_scales = 3;
         o->propagation = "deformed";
         o->prop_scales = 3;
         o->refine = "spherical";
         o->weight_pc = 0.2f;
       }, 0.95}};
  for (const Variant& variant : variants) {
    PatchMatchOptions o = FastOptions();
    variant.set(&o);
    PatchMatch pm(devices[0], o);
    PatchMatchInput in = scene.Input(0);
    in.labels = &labels;
    const PatchMatchOutput out = pm.Run(in);
    const double share = ShareWithin(out.depth, scene.depth[0], 0.01);
    std::printf("%-18s within 1%%: %.4f\n", variant.name, share);
    EXPECT_GE(share, variant.min_share) << variant.name;
  }
}

TEST(PatchMatch, SameSeedIsBitIdenticalOtherSeedIsNot) {
  const auto devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  const Scene scene;
  PatchMatchOptions o = FastOptions();
  o.num_iterations = 1;
  for (const DeviceInfo& device : devices) {
    PatchMatch a(device, o), b(device, o);
    const PatchMatchOutput ra = a.Run(scene.Input(0));
    const PatchMatchOutput rb = b.Run(scene.Input(0));
    ASSERT_EQ(ra.depth.data.size(), rb.depth.data.size());
    EXPECT_EQ(0, std::memcmp(ra.depth.data.data(), rb.depth.data.data(), ra.depth.data.size() * 4));
    EXPECT_EQ(0, std::memcmp(ra.normal.data.data(), rb.normal.data.data(), ra.normal.data.size() * 4));
    EXPECT_EQ(0, std::memcmp(ra.cost.data.data(), rb.cost.data.data(), ra.cost.data.size() * 4));
    o.seed = 8;
    PatchMatch c(device, o);
    const PatchMatchOutput rc = c.Run(scene.Input(0));
    EXPECT_NE(0, std::memcmp(ra.depth.data.data(), rc.depth.data.data(), ra.depth.data.size() * 4));
    o.seed = 7;
  }
}

TEST(PatchMatch, RejectsBadInputWithOneLineErrors) {
  const auto devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  const Scene scene;
  PatchMatch pm(devices[0], FastOptions());
  PatchMatchInput in = scene.Input(0);
  in.depth_min = 0;
  try {
    pm.Run(in);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--depth_min"), std::string::npos) << e.what();
  }
  in = scene.Input(0);
  in.sources.clear();
  EXPECT_THROW(pm.Run(in), Error);
  in = scene.Input(0);
  in.geometric = true;  // no source depth maps
  EXPECT_THROW(pm.Run(in), Error);
}

}  // namespace
}  // namespace sdmvs
