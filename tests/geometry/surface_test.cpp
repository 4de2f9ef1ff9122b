// Surface reconstruction: Poisson, scale-space and advancing-front on a sampled sphere
// (geometry and orientation checked against the analytic sphere), trimming, spacing, options.
#include "sdmvs/geometry/surface.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "sdmvs/core/error.h"
#include "sphere_samples.h"
#include "test_support.h"

namespace sdmvs {
namespace {

const Eigen::Vector3f kCentre(0.5f, 0.25f, -1.0f);
constexpr float kRadius = 2.0f;

PointCloud SphereCloud(size_t n, uint64_t seed) {
  PointCloud cloud;
  cloud.points = test::SampleSphere(n, kCentre, kRadius, seed, &cloud.normals);
  return cloud;
}

double ShareNearSphere(const std::vector<Eigen::Vector3f>& points, double relative) {
  size_t near = 0;
  for (const auto& p : points) {
    near += std::abs((p - kCentre).norm() - kRadius) <= relative * kRadius ? 1 : 0;
  }
  return points.empty() ? 0 : static_cast<double>(near) / points.size();
}

// Divergence theorem: the signed volume is positive when faces are counter-clockwise seen
// from outside, and equals the enclosed volume for a closed mesh.
double SignedVolume(const Mesh& mesh) {
  double volume = 0;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d a = (mesh.vertices[f[0]] - kCentre).cast<double>();
    const Eigen::Vector3d b = (mesh.vertices[f[1]] - kCentre).cast<double>();
    const Eigen::Vector3d c = (mesh.vertices[f[2]] - kCentre).cast<double>();
    volume += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

double Area(const Mesh& mesh) {
  double area = 0;
  for (const auto& f : mesh.faces) {
    area += 0.5 * (mesh.vertices[f[1]] - mesh.vertices[f[0]])
                      .cast<double>()
                      .cross((mesh.vertices[f[2]] - mesh.vertices[f[0]]).cast<double>())
                      .norm();
  }
  return area;
}

TEST(Surface, AverageSpacingOfAGrid) {
  std::vector<Eigen::Vector3f> grid;
  for (int x = 0; x < 50; ++x) {
    for (int y = 0; y < 50; ++y) grid.emplace_back(0.1f * x, 0.1f * y, 0.0f);
  }
  // Interior points: 4 neighbours at 0.1 (k = 4); borders pull the mean up a little.
  EXPECT_NEAR(AverageSpacing(grid, 4), 0.1, 0.004);
  EXPECT_THROW(AverageSpacing({Eigen::Vector3f::Zero()}, 4), Error);
}

TEST(Surface, PoissonReconstructsASphere) {
  const PointCloud cloud = SphereCloud(10000, 21);
  MeshOptions options;
  const double spacing = AverageSpacing(cloud.points, options.spacing_neighbors);
  Mesh mesh = ReconstructSurface(cloud, options, spacing);
  ASSERT_GT(mesh.faces.size(), 1000u);
  // Deterministic: the same cloud gives the same mesh.
  const Mesh again = ReconstructSurface(cloud, options, spacing);
  EXPECT_EQ(again.faces, mesh.faces);
  EXPECT_EQ(again.vertices, mesh.vertices);
  EXPECT_GT(ShareNearSphere(mesh.vertices, 0.01), 0.95);
  const double sphere_volume = 4.0 / 3.0 * M_PI * std::pow(kRadius, 3);
  EXPECT_NEAR(SignedVolume(mesh), sphere_volume, 0.03 * sphere_volume) << "outward, closed";
  // Nothing to trim on a closed, fully sampled sphere.
  const size_t faces = mesh.faces.size();
  EXPECT_EQ(TrimMesh(&mesh, cloud.points, options.trim_distance * spacing), 0u);
  EXPECT_EQ(mesh.faces.size(), faces);
}

TEST(Surface, PoissonOnAHemisphereIsTrimmedToTheData) {
  PointCloud full = SphereCloud(16000, 22);
  PointCloud half;
  for (size_t i = 0; i < full.points.size(); ++i) {
    if (full.points[i].z() - kCentre.z() > 0) {
      half.points.push_back(full.points[i]);
      half.normals.push_back(full.normals[i]);
    }
  }
  MeshOptions options;
  const double spacing = AverageSpacing(half.points, options.spacing_neighbors);
  Mesh mesh = ReconstructSurface(half, options, spacing);
  const double max_distance = options.trim_distance * spacing;
  // Poisson closes the open side (with triangles that grow away from the data, so few of them);
  // trimming must cut it off.
  auto below = [&] {
    size_t count = 0;
    for (const auto& v : mesh.vertices) count += v.z() < kCentre.z() - max_distance ? 1 : 0;
    return count;
  };
  EXPECT_GT(below(), 20u) << "no closing side to trim";
  const size_t removed = TrimMesh(&mesh, half.points, max_distance);
  EXPECT_GT(removed, 20u);
  // What is left lies on the sampled cap, within the trim distance of the data.
  EXPECT_EQ(below(), 0u);
  EXPECT_GT(ShareNearSphere(mesh.vertices, 0.01), 0.95);
  // Every vertex is used after trimming.
  std::vector<bool> used(mesh.vertices.size(), false);
  for (const auto& f : mesh.faces) {
    for (uint32_t v : f) used[v] = true;
  }
  EXPECT_EQ(std::count(used.begin(), used.end(), false), 0);
}

TEST(Surface, PoissonNeedsNormals) {
  PointCloud cloud = SphereCloud(2000, 23);
  cloud.normals.clear();
  try {
    ReconstructSurface(cloud, MeshOptions(), 0.05);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sdmvs clean"), std::string::npos);
  }
}

TEST(Surface, ScaleSpaceAndAdvancingFrontInterpolateTheSamples) {
  const PointCloud cloud = SphereCloud(8000, 24);
  for (const std::string method : {"scale_space", "advancing_front"}) {
    MeshOptions options;
    options.method = method;
    const double spacing = AverageSpacing(cloud.points, options.spacing_neighbors);
    Mesh mesh = ReconstructSurface(cloud, options, spacing);
    TrimMesh(&mesh, cloud.points, options.trim_distance * spacing);
    ASSERT_GT(mesh.faces.size(), 8000u) << method;
    // Vertices are input samples; the surface must cover the sphere's area (inscribed
    // triangles are slightly smaller than the sphere).
    EXPECT_GT(ShareNearSphere(mesh.vertices, 1e-6), 0.999) << method;
    const double area = 4 * M_PI * kRadius * kRadius;
    EXPECT_NEAR(Area(mesh), area, 0.08 * area) << method;
  }
}

TEST(Surface, TrimMeshRemovesFarFacesAndUnusedVertices) {
  Mesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}, {6, 5, 5}, {5, 6, 5}, {9, 9, 9}};
  mesh.faces = {{0, 1, 2}, {3, 4, 5}};
  const std::vector<Eigen::Vector3f> points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.3f, 0.3f, 0}};
  EXPECT_EQ(TrimMesh(&mesh, points, 0.5), 1u);
  ASSERT_EQ(mesh.faces.size(), 1u);
  ASSERT_EQ(mesh.vertices.size(), 3u);
  EXPECT_EQ(mesh.vertices[mesh.faces[0][1]], Eigen::Vector3f(1, 0, 0));
  // A big face whose corners are near data but whose centroid is not goes too.
  Mesh big;
  big.vertices = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}};
  big.faces = {{0, 1, 2}};
  EXPECT_EQ(TrimMesh(&big, {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}}, 1.0), 1u);
  EXPECT_TRUE(big.vertices.empty());
  Mesh bad;
  bad.vertices = {{0, 0, 0}};
  bad.faces = {{0, 0, 3}};
  EXPECT_THROW(TrimMesh(&bad, points, 1.0), Error);
}

TEST(Surface, LocalTrimFollowsTheLocalDensity) {
  // A dense grid (spacing 0.01) at x < 1 and a sparse one (spacing 0.1) at x > 2, in z = 0.
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 100; ++i) {
    for (int j = 0; j < 20; ++j) points.emplace_back(0.01f * i, 0.01f * j, 0.0f);
  }
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) points.emplace_back(2.0f + 0.1f * i, 0.1f * j, 0.0f);
  }
  const std::vector<float> spacing = LocalSpacing(points, 4);
  EXPECT_NEAR(spacing[20 * 50 + 10], 0.01, 1e-4);         // interior of the dense grid
  EXPECT_NEAR(spacing[2000 + 10 * 5 + 5], 0.1, 1e-3);    // interior of the sparse grid
  // Small faces 0.05 above each grid: within 2 local spacings of the sparse grid only.
  Mesh mesh;
  mesh.vertices = {{0.5f, 0.1f, 0.05f}, {0.51f, 0.1f, 0.05f}, {0.5f, 0.11f, 0.05f},
                   {2.5f, 0.5f, 0.05f}, {2.51f, 0.5f, 0.05f}, {2.5f, 0.51f, 0.05f}};
  mesh.faces = {{0, 1, 2}, {3, 4, 5}};
  Mesh global = mesh;
  EXPECT_EQ(TrimMeshLocal(&mesh, points, spacing, 2.0), 1u);
  ASSERT_EQ(mesh.faces.size(), 1u);
  EXPECT_GT(mesh.vertices[mesh.faces[0][0]].x(), 2.0f) << "the face over the sparse grid stays";
  // A global threshold of 2 average spacings keeps neither (the average is ~0.014).
  EXPECT_EQ(TrimMesh(&global, points, 2.0 * AverageSpacing(points, 4)), 2u);
  std::vector<float> short_list(3, 1.0f);
  EXPECT_THROW(TrimMeshLocal(&mesh, points, short_list, 2.0), Error);
}

TEST(Surface, OptionsAreChecked) {
  MeshOptions options;
  EXPECT_NO_THROW(options.Check());
  options.method = "marching_cubes";
  try {
    options.Check();
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("poisson, scale_space, advancing_front"), std::string::npos);
  }
  options = MeshOptions();
  options.poisson_angle = 45;
  EXPECT_THROW(options.Check(), Error);
  options = MeshOptions();
  options.trim_distance = -1;
  EXPECT_THROW(options.Check(), Error);
}

TEST(Surface, RunMeshingWritesEachFormat) {
  const std::string dir = test::TempDir();
  PointCloud cloud = SphereCloud(5000, 25);
  WritePly(dir + "/cleaned.ply", cloud);
  for (const std::string ext : {".ply", ".obj", ".off"}) {
    const MeshReport report = RunMeshing(dir + "/cleaned.ply", dir + "/mesh" + ext, MeshOptions());
    EXPECT_GT(report.faces, 500u);
    EXPECT_EQ(report.input_points, 5000u);
    const Mesh back = ReadMesh(dir + "/mesh" + ext);
    EXPECT_EQ(back.faces.size(), report.faces) << ext;
    EXPECT_EQ(back.vertices.size(), report.vertices) << ext;
    EXPECT_TRUE(FileHasFaces(dir + "/mesh" + ext));
  }
  EXPECT_FALSE(FileHasFaces(dir + "/cleaned.ply"));
  EXPECT_THROW(RunMeshing(dir + "/cleaned.ply", dir + "/mesh.stl", MeshOptions()), Error);
  EXPECT_FALSE(std::filesystem::exists(dir + "/mesh.stl"));
}

}  // namespace
}  // namespace sdmvs
