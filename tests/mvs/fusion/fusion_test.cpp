// Fusion on tiny analytic scenes.
//
// Scene "lattice": a fronto-parallel plane z = 10 seen by four cameras with identity rotation,
// translated along x so that the disparity between any two views is a whole number of pixels.
// Every pixel centre of every view then lands exactly on a pixel centre of every other view,
// so the expected result can be computed by counting: the surface sample in lattice column k
// (and row y) is seen by the set V(k) of views whose image contains it, and fusion must emit
// exactly one point for it when |V(k)| - 1 >= min_consistent, with visibility V(k) (the
// lowest-index view first, as views are fused in order), and none otherwise.
//
// Scene "tilted": a tilted plane seen by rotated cameras; checks geometry (points on the plane,
// normals equal to the plane normal) and that every view in a visibility list really sees the
// point. A fusion that unprojected the pixel corner instead of the centre would put points
// ~0.03 units off this plane.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include <opencv2/imgcodecs.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/mvs/fusion/fusion.h"
#include "test_support.h"

namespace sdmvs {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ---- lattice scene ---------------------------------------------------------------------------
constexpr int kWidth = 40;
constexpr int kHeight = 30;
constexpr double kFocal = 50;
constexpr double kPlaneZ = 10;
// Pixel shift of each view relative to the lattice: view i sees column k at u = k + shift[i].
const int kShift[4] = {0, -2, -4, 2};

Eigen::Matrix3d Intrinsics(double focal, int width, int height) {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = K(1, 1) = focal;
  K(0, 2) = width / 2.0;
  K(1, 2) = height / 2.0;
  return K;
}

std::array<uint8_t, 3> ViewColor(int view) {
  return {static_cast<uint8_t>(10 + 40 * view), static_cast<uint8_t>(250 - 50 * view),
          static_cast<uint8_t>(7 * view)};
}

struct LatticeScene {
  std::vector<FusionView> views;
  std::vector<Problem> problems;
};

LatticeScene MakeLatticeScene() {
  LatticeScene scene;
  for (int i = 0; i < 4; ++i) {
    FusionView view;
    view.camera.width = kWidth;
    view.camera.height = kHeight;
    view.camera.K = Intrinsics(kFocal, kWidth, kHeight);
    // Centre at x = b with shift = -focal * b / Z pixels.
    const double b = -kShift[i] * kPlaneZ / kFocal;
    view.camera.t = Eigen::Vector3d(-b, 0, 0);
    view.depth = DenseMap(kWidth, kHeight, 1, static_cast<float>(kPlaneZ));
    view.normal = DenseMap(kWidth, kHeight, 3, 0.0f);
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) view.normal.At(x, y, 2) = -1.0f;
    }
    const auto color = ViewColor(i);
    view.rgb.resize(kWidth * kHeight * 3);
    for (int p = 0; p < kWidth * kHeight; ++p) {
      for (int c = 0; c < 3; ++c) view.rgb[3 * p + c] = color[c];
    }
    scene.views.push_back(std::move(view));
    Problem problem;
    problem.ref = i;
    for (int s = 0; s < 4; ++s) {
      if (s != i) problem.srcs.push_back(s);
    }
    problem.depth_min = 5;
    problem.depth_max = 15;
    scene.problems.push_back(problem);
  }
  return scene;
}

// Expected points of the lattice scene keyed by (column k, row y): the visibility list.
// `unusable` views never agree with anyone (perturbed maps).
std::map<std::pair<int, int>, std::vector<uint32_t>> ExpectedLattice(
    int min_consistent, const std::set<int>& unusable) {
  std::map<std::pair<int, int>, std::vector<uint32_t>> expected;
  for (int k = -10; k < kWidth + 10; ++k) {
    std::vector<uint32_t> seen;
    for (int i = 0; i < 4; ++i) {
      const int u = k + kShift[i];
      if (u >= 0 && u < kWidth && !unusable.count(i)) seen.push_back(i);
    }
    if (static_cast<int>(seen.size()) - 1 < min_consistent) continue;
    for (int y = 0; y < kHeight; ++y) expected[{k, y}] = seen;
  }
  return expected;
}

// Compares a fused lattice cloud with the expected points, one by one.
void ExpectLatticeCloud(const PointCloud& cloud,
                        const std::map<std::pair<int, int>, std::vector<uint32_t>>& expected,
                        bool check_normals_and_colors = true) {
  ASSERT_EQ(cloud.points.size(), expected.size());
  ASSERT_EQ(cloud.normals.size(), cloud.points.size());
  ASSERT_EQ(cloud.colors.size(), cloud.points.size());
  ASSERT_EQ(cloud.visibility.size(), cloud.points.size());
  std::set<std::pair<int, int>> found;
  for (size_t p = 0; p < cloud.points.size(); ++p) {
    const Eigen::Vector3d X = cloud.points[p].cast<double>();
    // Lattice column and row from the position (pixel centres at k + 0.5 in view 0).
    const double kc = X.x() * kFocal / kPlaneZ + kWidth / 2.0 - 0.5;
    const double yc = X.y() * kFocal / kPlaneZ + kHeight / 2.0 - 0.5;
    const int k = static_cast<int>(std::lround(kc));
    const int y = static_cast<int>(std::lround(yc));
    // The mean of identical samples is the sample itself.
    EXPECT_NEAR(kc, k, 1e-4) << "point " << p;
    EXPECT_NEAR(yc, y, 1e-4) << "point " << p;
    EXPECT_NEAR(X.z(), kPlaneZ, 1e-4) << "point " << p;
    const auto it = expected.find({k, y});
    ASSERT_NE(it, expected.end()) << "unexpected point at column " << k << " row " << y;
    EXPECT_TRUE(found.insert({k, y}).second) << "two points at column " << k << " row " << y;
    EXPECT_EQ(cloud.visibility[p], it->second) << "column " << k << " row " << y;
    if (check_normals_and_colors) {
      EXPECT_NEAR((cloud.normals[p].cast<double>() - Eigen::Vector3d(0, 0, -1)).norm(), 0, 1e-6);
      for (int c = 0; c < 3; ++c) {
        double sum = 0;
        for (uint32_t v : it->second) sum += ViewColor(v)[c];
        EXPECT_EQ(cloud.colors[p][c], std::lround(sum / it->second.size()))
            << "channel " << c << " of column " << k;
      }
    }
  }
}

TEST(Fusion, LatticeEverySampleFusesOnce) {
  const LatticeScene scene = MakeLatticeScene();
  FusionOptions options;
  const PointCloud cloud = FuseDepthMaps(scene.views, scene.problems, options);
  const auto expected = ExpectedLattice(options.min_consistent, {});
  // Columns seen by >= 3 of the 4 views: k in [0, 35] plus... computed, but at least the
  // centre of the image must be there.
  EXPECT_GT(expected.size(), static_cast<size_t>(30 * kHeight));
  ExpectLatticeCloud(cloud, expected);
}

TEST(Fusion, MinConsistentIsRespected) {
  const LatticeScene scene = MakeLatticeScene();
  for (int min_consistent : {1, 2, 3}) {
    SCOPED_TRACE("min_consistent " + std::to_string(min_consistent));
    FusionOptions options;
    options.min_consistent = min_consistent;
    const PointCloud cloud = FuseDepthMaps(scene.views, scene.problems, options);
    for (const auto& visible : cloud.visibility) {
      EXPECT_GE(static_cast<int>(visible.size()), min_consistent + 1);
    }
    ExpectLatticeCloud(cloud, ExpectedLattice(min_consistent, {}));
  }
  // Four views can never give four consistent sources.
  FusionOptions options;
  options.min_consistent = 4;
  EXPECT_TRUE(FuseDepthMaps(scene.views, scene.problems, options).points.empty());
}

TEST(Fusion, PerturbedDepthsAreNotConsistent) {
  LatticeScene scene = MakeLatticeScene();
  for (float& d : scene.views[2].depth.data) d *= 1.05f;
  const PointCloud cloud = FuseDepthMaps(scene.views, scene.problems, FusionOptions());
  for (const auto& visible : cloud.visibility) {
    EXPECT_EQ(std::count(visible.begin(), visible.end(), 2u), 0);
  }
  ExpectLatticeCloud(cloud, ExpectedLattice(2, {2}));

  // 5 % is accepted once the threshold is above it.
  FusionOptions loose;
  loose.max_depth_diff = 0.06;
  loose.max_reproj_error = 40;  // the scaled depth also moves the reprojection
  const PointCloud loose_cloud = FuseDepthMaps(scene.views, scene.problems, loose);
  size_t with_view2 = 0;
  for (const auto& visible : loose_cloud.visibility) {
    with_view2 += std::count(visible.begin(), visible.end(), 2u);
  }
  EXPECT_GT(with_view2, 0u);
}

TEST(Fusion, NormalThresholdIsRespected) {
  LatticeScene scene = MakeLatticeScene();
  const double angle = 15 * kPi / 180;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      scene.views[1].normal.At(x, y, 0) = static_cast<float>(std::sin(angle));
      scene.views[1].normal.At(x, y, 2) = static_cast<float>(-std::cos(angle));
    }
  }
  FusionOptions strict;  // 10 degrees
  ExpectLatticeCloud(FuseDepthMaps(scene.views, scene.problems, strict), ExpectedLattice(2, {1}));
  FusionOptions loose;
  loose.max_normal_error = 20;
  ExpectLatticeCloud(FuseDepthMaps(scene.views, scene.problems, loose), ExpectedLattice(2, {}),
                     /*check_normals_and_colors=*/false);
}

TEST(Fusion, OnlyListedSourcesAreUsed) {
  LatticeScene scene = MakeLatticeScene();
  // View 0 may only use view 1: with min_consistent 1 its samples list {0, 1} at most.
  scene.problems[0].srcs = {1};
  FusionOptions options;
  options.min_consistent = 1;
  const PointCloud cloud = FuseDepthMaps(scene.views, scene.problems, options);
  for (const auto& visible : cloud.visibility) {
    if (visible.front() == 0) {
      EXPECT_EQ(visible, (std::vector<uint32_t>{0, 1}));
    }
  }
}

TEST(Fusion, SourcePixelsAreConsumedOnce) {
  // View 0 has twice the resolution of views 1 and 2 (same centre and field of view), so four
  // reference pixels fall into each source pixel, 0.71 px from its centre in the reference.
  // The first of the four (in raster order) consumes the source pixels; the other three then
  // find no free source, and views 1 and 2 are consumed entirely: one point per source pixel.
  LatticeScene scene = MakeLatticeScene();
  scene.views.resize(3);
  scene.problems.resize(3);
  for (int i = 0; i < 3; ++i) {
    scene.views[i].camera.t.setZero();
    scene.problems[i].srcs.clear();
    for (int s = 0; s < 3; ++s) {
      if (s != i) scene.problems[i].srcs.push_back(s);
    }
  }
  FusionView& fine = scene.views[0];
  fine.camera.width = 2 * kWidth;
  fine.camera.height = 2 * kHeight;
  fine.camera.K = Intrinsics(2 * kFocal, 2 * kWidth, 2 * kHeight);
  fine.depth = DenseMap(2 * kWidth, 2 * kHeight, 1, static_cast<float>(kPlaneZ));
  fine.normal = DenseMap(2 * kWidth, 2 * kHeight, 3, 0.0f);
  for (int p = 0; p < 4 * kWidth * kHeight; ++p) fine.normal.Plane(2)[p] = -1.0f;
  fine.rgb.clear();
  const PointCloud cloud = FuseDepthMaps(scene.views, scene.problems, FusionOptions());
  ASSERT_EQ(cloud.points.size(), static_cast<size_t>(kWidth * kHeight));
  for (size_t p = 0; p < cloud.points.size(); ++p) {
    EXPECT_EQ(cloud.visibility[p], (std::vector<uint32_t>{0, 1, 2}));
    // Colour from the two sources only (view 0 has none).
    EXPECT_EQ(cloud.colors[p][0], (ViewColor(1)[0] + ViewColor(2)[0] + 1) / 2);
  }
  // The 0.71 px reprojection error is rejected by a 0.5 px threshold: view 0 fuses nothing.
  // View 1 then fuses as the reference: its pixel centre lands on a corner of four fine
  // pixels, whose centre reprojects 0.35 px away in view 1, so view 0 is consistent there.
  FusionOptions strict;
  strict.max_reproj_error = 0.5;
  const PointCloud strict_cloud = FuseDepthMaps(scene.views, scene.problems, strict);
  ASSERT_EQ(strict_cloud.points.size(), static_cast<size_t>(kWidth * kHeight));
  for (const auto& visible : strict_cloud.visibility) {
    EXPECT_EQ(visible, (std::vector<uint32_t>{1, 0, 2}));
  }
  strict.max_reproj_error = 0.75;
  EXPECT_EQ(FuseDepthMaps(scene.views, scene.problems, strict).points.size(), cloud.points.size());
}

TEST(Fusion, ViewsWithoutMapsAreSkipped) {
  LatticeScene scene = MakeLatticeScene();
  scene.views[3].depth = DenseMap();
  scene.views[3].normal = DenseMap();
  const PointCloud cloud = FuseDepthMaps(scene.views, scene.problems, FusionOptions());
  ExpectLatticeCloud(cloud, ExpectedLattice(2, {3}));
}

TEST(Fusion, RejectsInconsistentInput) {
  LatticeScene scene = MakeLatticeScene();
  {
    auto problems = scene.problems;
    problems[1].srcs.push_back(7);
    EXPECT_THROW(FuseDepthMaps(scene.views, problems, FusionOptions()), Error);
  }
  {
    auto problems = scene.problems;
    problems.pop_back();
    EXPECT_THROW(FuseDepthMaps(scene.views, problems, FusionOptions()), Error);
  }
  {
    auto views = scene.views;
    views[2].normal = DenseMap(kWidth - 1, kHeight, 3);
    EXPECT_THROW(FuseDepthMaps(views, scene.problems, FusionOptions()), Error);
  }
  {
    auto views = scene.views;
    views[2].rgb.resize(5);
    EXPECT_THROW(FuseDepthMaps(views, scene.problems, FusionOptions()), Error);
  }
}

TEST(Fusion, OptionsCheckNamesTheOption) {
  FusionOptions options;
  EXPECT_NO_THROW(options.Check());
  options.input_type = "foo";
  try {
    options.Check();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "--Fusion.input_type 'foo': allowed values are geometric, photometric");
  }
  options = FusionOptions();
  options.min_consistent = 0;
  EXPECT_THROW(options.Check(), Error);
  options = FusionOptions();
  options.max_normal_error = -1;
  EXPECT_THROW(options.Check(), Error);
  options = FusionOptions();
  options.max_reproj_error = std::nan("");
  EXPECT_THROW(options.Check(), Error);
}

// ---- RunFusion: the same lattice scene written as a workspace --------------------------------
// The images and the model's cameras are at twice the maps' resolution, so RunFusion has to
// scale the cameras to the maps (Camera::Resized) and resample the images; the result must
// equal the in-memory fusion of the lattice scene.
Workspace WriteLatticeWorkspace(const LatticeScene& scene, const std::string& dir,
                                const std::string& kind) {
  Workspace ws;
  ws.root = dir;
  ws.output_root = dir;
  ws.format = "colmap";
  std::filesystem::create_directories(dir + "/images");
  for (size_t i = 0; i < scene.views.size(); ++i) {
    View view;
    view.name = "v" + std::to_string(i) + ".png";
    view.path = dir + "/images/" + view.name;
    view.camera = scene.views[i].camera.Resized(2 * kWidth, 2 * kHeight);
    const auto color = ViewColor(static_cast<int>(i));
    cv::Mat image(2 * kHeight, 2 * kWidth, CV_8UC3, cv::Scalar(color[2], color[1], color[0]));
    EXPECT_TRUE(cv::imwrite(view.path, image));
    ws.model.views.push_back(view);
  }
  ws.problems = scene.problems;
  for (size_t i = 0; i < scene.views.size(); ++i) {
    WriteDenseMap(ws.DepthMapPath(static_cast<int>(i), kind), scene.views[i].depth);
    WriteDenseMap(ws.NormalMapPath(static_cast<int>(i), kind), scene.views[i].normal);
  }
  return ws;
}

TEST(Fusion, RunFusionReadsScalesWritesAndResumes) {
  const LatticeScene scene = MakeLatticeScene();
  const std::string dir = test::TempDir();
  const Workspace ws = WriteLatticeWorkspace(scene, dir, "geometric");
  FusionOptions options;
  const FusionReport report = RunFusion(ws, options, /*overwrite=*/false);
  EXPECT_EQ(report.path, ws.FusedPath());
  const PointCloud expected = FuseDepthMaps(scene.views, scene.problems, options);
  ASSERT_EQ(report.num_points, expected.points.size());
  const PointCloud cloud = ReadPly(ws.FusedPath());
  ASSERT_EQ(cloud.points.size(), expected.points.size());
  for (size_t p = 0; p < cloud.points.size(); ++p) {
    ASSERT_NEAR((cloud.points[p] - expected.points[p]).norm(), 0, 1e-5) << p;
    ASSERT_EQ(cloud.colors[p], expected.colors[p]) << p;
  }
  EXPECT_EQ(ReadPlyVisibility(ws.FusedPath() + ".vis"), expected.visibility);

  // Resume: fused.ply made with the same maps and options is kept (its count reported); other
  // options make it again; overwrite makes it again whatever its record says.
  testing::internal::CaptureStdout();
  EXPECT_EQ(RunFusion(ws, options, false).num_points, expected.points.size());
  EXPECT_NE(testing::internal::GetCapturedStdout().find("skipped"), std::string::npos);
  FusionOptions strict = options;
  strict.min_consistent = 3;
  testing::internal::CaptureStdout();
  const size_t strict_points = RunFusion(ws, strict, false).num_points;
  EXPECT_EQ(testing::internal::GetCapturedStdout().find("skipped"), std::string::npos);
  EXPECT_LT(strict_points, expected.points.size());
  EXPECT_EQ(RunFusion(ws, strict, true).num_points, strict_points);
}

TEST(Fusion, RunFusionNamesTheMissingMap) {
  const LatticeScene scene = MakeLatticeScene();
  const std::string dir = test::TempDir();
  const Workspace ws = WriteLatticeWorkspace(scene, dir, "photometric");
  try {
    RunFusion(ws, FusionOptions(), false);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(ws.DepthMapPath(0, "geometric")), std::string::npos) << message;
    EXPECT_NE(message.find("--Fusion.input_type photometric"), std::string::npos) << message;
  }
  FusionOptions photometric;
  photometric.input_type = "photometric";
  EXPECT_GT(RunFusion(ws, photometric, false).num_points, 0u);
}

// ---- tilted scene ----------------------------------------------------------------------------
struct TiltedScene {
  std::vector<FusionView> views;
  std::vector<Problem> problems;
  Eigen::Vector3d normal;  // unit plane normal, facing the cameras
  double offset = 0;       // plane: normal . X = offset
};

Eigen::Matrix3d LookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  return R;
}

TiltedScene MakeTiltedScene() {
  TiltedScene scene;
  const Eigen::Vector3d target(0, 0, 10);
  scene.normal = Eigen::Vector3d(0.25, -0.3, -1).normalized();
  scene.offset = scene.normal.dot(target);
  const std::vector<Eigen::Vector3d> centres = {
      {0, 0, 0}, {1.2, 0.3, 0.2}, {-1.0, 0.5, -0.3}, {0.3, -1.1, 0.1}, {-0.4, -0.8, 0.4}};
  const int width = 48, height = 36;
  for (size_t i = 0; i < centres.size(); ++i) {
    FusionView view;
    Camera& camera = view.camera;
    camera.width = width;
    camera.height = height;
    camera.K = Intrinsics(55, width, height);
    camera.R = LookAt(centres[i], target);
    camera.t = -camera.R * centres[i];
    view.depth = DenseMap(width, height, 1);
    view.normal = DenseMap(width, height, 3);
    const Eigen::Vector3d n_cam = camera.R * scene.normal;
    const Eigen::Matrix3d K_inv = camera.K.inverse();
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const Eigen::Vector3d ray_cam = K_inv * Eigen::Vector3d(x + 0.5, y + 0.5, 1);  // z = 1
        const Eigen::Vector3d ray_world = camera.R.transpose() * ray_cam;
        const double depth =
            (scene.offset - scene.normal.dot(centres[i])) / scene.normal.dot(ray_world);
        view.depth.At(x, y) = static_cast<float>(depth);
        for (int c = 0; c < 3; ++c) view.normal.At(x, y, c) = static_cast<float>(n_cam[c]);
      }
    }
    scene.views.push_back(std::move(view));
    Problem problem;
    problem.ref = static_cast<int>(i);
    for (size_t s = 0; s < centres.size(); ++s) {
      if (s != i) problem.srcs.push_back(static_cast<int>(s));
    }
    scene.problems.push_back(problem);
  }
  return scene;
}

TEST(Fusion, TiltedPlanePointsLieOnThePlane) {
  const TiltedScene scene = MakeTiltedScene();
  // The depth maps themselves must face the cameras (sanity of the scene).
  ASSERT_LT((scene.views[0].camera.R * scene.normal).z(), 0);
  const PointCloud cloud = FuseDepthMaps(scene.views, scene.problems, FusionOptions());
  const size_t pixels =
      static_cast<size_t>(scene.views[0].depth.width) * scene.views[0].depth.height;
  EXPECT_GT(cloud.points.size(), pixels / 2);
  EXPECT_TRUE(cloud.colors.size() == cloud.points.size());
  size_t sources_seen = 0;
  for (size_t p = 0; p < cloud.points.size(); ++p) {
    const Eigen::Vector3d X = cloud.points[p].cast<double>();
    ASSERT_NEAR(scene.normal.dot(X), scene.offset, 1e-4) << "point " << p;
    ASSERT_NEAR((cloud.normals[p].cast<double>() - scene.normal).norm(), 0, 1e-5) << "point " << p;
    const auto& visible = cloud.visibility[p];
    ASSERT_GE(visible.size(), 3u);
    EXPECT_EQ(std::set<uint32_t>(visible.begin(), visible.end()).size(), visible.size());
    sources_seen += visible.size() - 1;
    // Every listed view sees the point: inside its image, at the depth its map holds.
    for (uint32_t v : visible) {
      const Camera& camera = scene.views[v].camera;
      const Eigen::Vector3d Xc = camera.R * X + camera.t;
      const Eigen::Vector3d uvw = camera.K * Xc;
      const double u = uvw.x() / uvw.z(), w = uvw.y() / uvw.z();
      ASSERT_TRUE(u >= -1 && w >= -1 && u <= camera.width + 1 && w <= camera.height + 1)
          << "point " << p << " not inside view " << v;
      const int px = std::clamp(static_cast<int>(std::floor(u)), 0, camera.width - 1);
      const int py = std::clamp(static_cast<int>(std::floor(w)), 0, camera.height - 1);
      EXPECT_NEAR(Xc.z(), scene.views[v].depth.At(px, py), 0.01 * Xc.z())
          << "point " << p << " view " << v;
    }
  }
  // Mostly more than the minimum of two sources agree on an exact plane.
  EXPECT_GT(sources_seen, 2 * cloud.points.size());
}

}  // namespace
}  // namespace sdmvs
