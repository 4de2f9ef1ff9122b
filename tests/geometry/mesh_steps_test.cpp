// The steps around surface reconstruction (sdmvs/geometry/mesh_steps.h) on analytic cases.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sdmvs/geometry/mesh_steps.h"
#include "sdmvs/geometry/surface.h"
#include "sphere_samples.h"

namespace sdmvs {
namespace {

TEST(MeshSteps, UsablePointsDropBadOnesAndMergeDuplicates) {
  PointCloud cloud;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cloud.points = {{0, 0, 0}, {1, 0, 0}, {1, 0, 0}, {nan, 0, 0}, {2, 0, 0}};
  cloud.normals = {{0, 0, 2}, {0, 0, 1}, {0, 1, 0}, {0, 0, 1}, {0, 0, 0}};
  cloud.colors = {{10, 10, 10}, {100, 0, 0}, {200, 0, 0}, {1, 1, 1}, {2, 2, 2}};
  size_t unusable = 0, duplicates = 0;
  const PointCloud usable = UsablePoints(cloud, true, &unusable, &duplicates);
  EXPECT_EQ(unusable, 2u);    // the NaN position, the zero normal
  EXPECT_EQ(duplicates, 1u);  // (1, 0, 0) twice
  ASSERT_EQ(usable.points.size(), 2u);
  EXPECT_EQ(usable.points[0], Eigen::Vector3f(0, 0, 0));
  EXPECT_NEAR(usable.normals[0].norm(), 1.0f, 1e-6f) << "normals come out unit";
  EXPECT_EQ(usable.points[1], Eigen::Vector3f(1, 0, 0));
  // The merged normal is the mean direction of (0,0,1) and (0,1,0); the colour the mean.
  EXPECT_NEAR(usable.normals[1].y(), std::sqrt(0.5f), 1e-6f);
  EXPECT_NEAR(usable.normals[1].z(), std::sqrt(0.5f), 1e-6f);
  EXPECT_EQ(usable.colors[1][0], 150);
  // Without the normal requirement the zero-normal point stays.
  EXPECT_EQ(UsablePoints(cloud, false).points.size(), 3u);
}

TEST(MeshSteps, ThinToBudgetFitsAndAveragesEachCell) {
  PointCloud cloud;
  cloud.points = test::SampleSphere(20000, Eigen::Vector3f(0, 0, 0), 1.0f, 5, &cloud.normals);
  double cell = 0;
  EXPECT_EQ(ThinToBudget(cloud, 0, &cell).points.size(), 20000u);
  EXPECT_EQ(cell, 0);
  EXPECT_EQ(ThinToBudget(cloud, 30000, &cell).points.size(), 20000u);
  const PointCloud thin = ThinToBudget(cloud, 5000, &cell);
  EXPECT_LE(thin.points.size(), 5000u);
  EXPECT_GE(thin.points.size(), 4500u) << "the cell fits the budget within a few percent";
  EXPECT_GT(cell, 0);
  ASSERT_EQ(thin.normals.size(), thin.points.size());
  for (size_t i = 0; i < thin.points.size(); ++i) {
    // A cell's mean lies just inside the unit sphere; its normal stays radial.
    EXPECT_NEAR(thin.points[i].norm(), 1.0f, cell) << i;
    EXPECT_GT(thin.normals[i].dot(thin.points[i].normalized()), 0.95f) << i;
  }
  double again = 0;
  const PointCloud repeat = ThinToBudget(cloud, 5000, &again);
  EXPECT_EQ(again, cell);
  EXPECT_EQ(repeat.points, thin.points) << "deterministic";
}

// Two triangles far apart: the piece nearest to fewer than the share of the points goes.
TEST(MeshSteps, SmallPiecesNearFewPointsGo) {
  Mesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {50, 0, 0}, {51, 0, 0}, {50, 1, 0}};
  mesh.faces = {{0, 1, 2}, {1, 3, 2}, {4, 5, 6}};
  std::vector<Eigen::Vector3f> points(99, Eigen::Vector3f(0.5f, 0.5f, 0));
  points.emplace_back(50.2f, 0.2f, 0);  // 1 % of the points near the far triangle
  Mesh keep = mesh;
  EXPECT_EQ(RemoveSmallComponents(&keep, points, 0.005, 2.0), 0u);
  EXPECT_EQ(keep.faces.size(), 3u);
  // A point farther than the reach from every vertex supports nothing: with 2 % needed and the
  // far point's support not counted, the far piece goes even at a small share.
  Mesh unreached = mesh;
  points.back() = Eigen::Vector3f(50.2f, 0.2f, 10.0f);
  EXPECT_EQ(RemoveSmallComponents(&unreached, points, 0.005, 2.0), 1u);
  points.back() = Eigen::Vector3f(50.2f, 0.2f, 0);
  EXPECT_EQ(RemoveSmallComponents(&mesh, points, 0.02, 2.0), 1u);
  ASSERT_EQ(mesh.faces.size(), 2u);
  EXPECT_EQ(mesh.vertices.size(), 4u) << "the far piece's vertices go too";
}

TEST(MeshSteps, VertexNormalsFaceOutAndColoursComeFromTheNearestPoints) {
  PointCloud cloud;
  cloud.points = test::SampleSphere(4000, Eigen::Vector3f(1, 2, 3), 0.5f, 9, &cloud.normals);
  for (const Eigen::Vector3f& p : cloud.points) {
    // Red above the centre, blue below.
    cloud.colors.push_back(p.z() > 3 ? std::array<uint8_t, 3>{255, 0, 0} : std::array<uint8_t, 3>{0, 0, 255});
  }
  MeshOptions options;
  Mesh mesh = ReconstructSurface(cloud, options, AverageSpacing(cloud.points, options.spacing_neighbors));
  ComputeVertexNormals(&mesh);
  TransferVertexColors(&mesh, cloud);
  ASSERT_EQ(mesh.normals.size(), mesh.vertices.size());
  ASSERT_EQ(mesh.colors.size(), mesh.vertices.size());
  size_t outward = 0, matching = 0;
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Eigen::Vector3f radial = (mesh.vertices[v] - Eigen::Vector3f(1, 2, 3)).normalized();
    outward += mesh.normals[v].dot(radial) > 0.9f;
    const bool up = mesh.vertices[v].z() > 3;
    if (std::abs(mesh.vertices[v].z() - 3) > 0.05f) matching += (mesh.colors[v][0] == 255) == up;
    else ++matching;
  }
  EXPECT_GT(outward, mesh.vertices.size() * 99 / 100);
  EXPECT_EQ(matching, mesh.vertices.size());
  EXPECT_GT(CoveredShare(mesh, cloud.points, 0.01), 0.99);
  EXPECT_EQ(CoveredShare(Mesh(), cloud.points, 0.01), 0.0);
}

}  // namespace
}  // namespace sdmvs
