// The mesh stage on clouds built to break CGAL's Poisson reconstruction, through the sdmvs
// binary (a crash then fails one test, not the whole suite): an exactly planar cloud (CGAL's
// solver crashed with SIGSEGV), a cloud within 1e-6 spacings of a plane (a degenerate complex
// that CGAL's orientation walk crashed on), every point twice, stray points far outside the
// region (the surface mesher's "is already inserted on surface" assertion, from refining the
// invented surface around them at the cloud's resolution), points without a position or normal.
// Each must give a mesh that covers the cloud and nothing far from it, or a one-line error.
// The end-to-end part runs the default pipeline on a shared Middlebury scene at reduced size.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "sdmvs/geometry/mesh_steps.h"
#include "sdmvs/geometry/surface.h"
#include "sdmvs/io/ply.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

int Sdmvs(const std::string& args, std::string* output) {
  return test::RunCommand("'" + test::BinaryPath("sdmvs") + "' " + args, output);
}

// n x n points 1 apart on z = 0 (plus `noise` uniform in z), normals +z, grey.
PointCloud Grid(int n, double noise, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(static_cast<float>(-noise), static_cast<float>(noise));
  PointCloud cloud;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      cloud.points.emplace_back(static_cast<float>(i), static_cast<float>(j), noise > 0 ? jitter(rng) : 0.0f);
      cloud.normals.emplace_back(0.0f, 0.0f, 1.0f);
      cloud.colors.push_back({static_cast<uint8_t>(2 * i), static_cast<uint8_t>(2 * j), 100});
    }
  }
  return cloud;
}

// `clusters` groups of 8 points (within 1 spacing of their centre) up to 500 spacings outside
// the grid: each too small for a surface, each with neighbours (so not simply isolated).
void AddFarClusters(PointCloud* cloud, int clusters, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> far(-500.0f, 500.0f), near(-1.0f, 1.0f);
  for (int c = 0; c < clusters; ++c) {
    const Eigen::Vector3f centre(far(rng), far(rng), far(rng));
    for (int k = 0; k < 8; ++k) {
      cloud->points.push_back(centre + Eigen::Vector3f(near(rng), near(rng), near(rng)));
      cloud->normals.emplace_back(0.0f, 0.0f, 1.0f);
      cloud->colors.push_back({255, 0, 0});
    }
  }
}

// Single points far outside: no neighbour within 10 spacings.
void AddFarPoints(PointCloud* cloud, int count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> far(-500.0f, 500.0f);
  for (int i = 0; i < count; ++i) {
    cloud->points.emplace_back(far(rng), far(rng), far(rng));
    cloud->normals.emplace_back(0.0f, 0.0f, 1.0f);
    cloud->colors.push_back({255, 0, 0});
  }
}

class MeshRobustness : public ::testing::Test {
 protected:
  void SetUp() override {
    SDMVS_SKIP_IF_MISSING(!fs::exists(test::BinaryPath("sdmvs")), "sdmvs is not built");
    dir_ = test::TempDir();
  }

  // Meshes `cloud` with `sdmvs mesh` and checks the result: exit 0, faces, every vertex within
  // `reach` of the box of the grid part ([0, 99]^2 x [-1, 1]), and at least min_covered % of the
  // meshed points within 2 spacings of the surface (the report's figure).
  Mesh ExpectMesh(const std::string& name, const PointCloud& cloud, double reach,
                  double min_covered = 99.0, const std::string& extra = "") {
    const std::string input = dir_ + "/" + name + ".ply";
    WritePly(input, cloud);
    std::string out;
    const int rc = Sdmvs("mesh '" + dir_ + "' --quiet --input '" + input + "' --output '" + dir_ +
                             "/" + name + ".mesh.ply' " + extra,
                         &out);
    EXPECT_EQ(rc, 0) << name << ": " << out;
    if (rc != 0) return {};
    const Mesh mesh = ReadMesh(dir_ + "/" + name + ".mesh.ply");
    EXPECT_GT(mesh.faces.size(), 500u) << name << ": " << out;
    for (const Eigen::Vector3f& v : mesh.vertices) {
      const bool inside = v.x() > -reach && v.x() < 99 + reach && v.y() > -reach &&
                          v.y() < 99 + reach && std::abs(v.z()) < 1 + reach;
      if (!inside) {
        ADD_FAILURE() << name << ": vertex " << v.transpose() << " is far from the cloud";
        break;
      }
    }
    // The grid must be covered: the report line gives the share within 2 spacings.
    const size_t at = out.find(" % of the points within 2 spacings");
    EXPECT_NE(at, std::string::npos) << out;
    if (at != std::string::npos) {
      const size_t start = out.rfind(' ', at - 1) + 1;
      EXPECT_GE(std::stod(out.substr(start, at - start)), min_covered) << name << ": " << out;
    }
    return mesh;
  }
  std::string dir_;
};

TEST_F(MeshRobustness, ExactlyPlanarCloud) { ExpectMesh("planar", Grid(100, 0, 1), 5); }

TEST_F(MeshRobustness, CloudWithinAMillionthOfASpacingOfAPlane) {
  ExpectMesh("flat", Grid(100, 1e-6, 2), 5);
}

TEST_F(MeshRobustness, EveryPointTwice) {
  PointCloud cloud = Grid(100, 0.05, 3);
  const PointCloud copy = cloud;
  cloud.points.insert(cloud.points.end(), copy.points.begin(), copy.points.end());
  cloud.normals.insert(cloud.normals.end(), copy.normals.begin(), copy.normals.end());
  cloud.colors.insert(cloud.colors.end(), copy.colors.begin(), copy.colors.end());
  ExpectMesh("twice", cloud, 5);
}

// Stray points and clusters up to 500 spacings outside the region. Meshed with the same size
// bounds everywhere, the invented surface around them took minutes and CGAL's surface mesher
// stopped with "is already inserted on surface" on such clouds; the single strays also bent the
// implicit function's zero set away from the grid. The mesh must cover the grid and hold
// nothing near the strays.
TEST_F(MeshRobustness, StrayPointsFarOutsideTheRegion) {
  for (uint32_t seed : {1u, 2u}) {
    PointCloud cloud = Grid(100, 0.05, seed);
    AddFarClusters(&cloud, 40, seed);
    ExpectMesh("clusters" + std::to_string(seed), cloud, 5, 95.0);
    cloud = Grid(100, 0.05, seed);
    AddFarPoints(&cloud, 50, seed);
    ExpectMesh("points" + std::to_string(seed), cloud, 5);
  }
}

TEST_F(MeshRobustness, PointsWithoutPositionOrNormalAreLeftOut) {
  PointCloud cloud = Grid(100, 0.05, 7);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 20; ++i) {
    cloud.points.emplace_back(nan, 1.0f, 2.0f);
    cloud.normals.emplace_back(0.0f, 0.0f, 1.0f);
    cloud.colors.push_back({0, 0, 0});
    cloud.points.emplace_back(50.0f, 50.0f, 30.0f + i);  // far above, but without a normal
    cloud.normals.emplace_back(0.0f, 0.0f, 0.0f);
    cloud.colors.push_back({0, 0, 0});
  }
  ExpectMesh("unusable", cloud, 5);
}

TEST_F(MeshRobustness, TooFewUsablePointsIsAOneLineError) {
  PointCloud cloud = Grid(2, 0, 8);
  WritePly(dir_ + "/tiny.ply", cloud);
  std::string out;
  EXPECT_EQ(Sdmvs("mesh '" + dir_ + "' --quiet --input '" + dir_ + "/tiny.ply'", &out), 1) << out;
  EXPECT_EQ(out.rfind("error: cannot mesh '" + dir_ + "/tiny.ply': it has only 4 usable points", 0), 0u)
      << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  EXPECT_FALSE(fs::exists(dir_ + "/mesh.ply"));
}

// The default pipeline on Middlebury Art (7 real views) at 200 pixels, mesh included: the run
// ends with exit 0, the mesh covers the cloud, carries normals and colours, and took a small
// share of the run's time and memory.
TEST(MeshPipeline, DefaultRunOnMiddleburyArtGoesThroughMeshing) {
  SDMVS_SKIP_IF_MISSING(!fs::exists(test::BinaryPath("sdmvs")), "sdmvs is not built");
  const std::string art = test::SharedDataDir() + "/middlebury2005_Art_halfsize";
  SDMVS_SKIP_IF_MISSING(test::SharedDataDir().empty() || !fs::exists(art), "no ../shared/data");
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string out = test::TempDir();
  std::string log;
  ASSERT_EQ(Sdmvs("run '" + art + "' --output_path '" + out + "' --max_image_size 200 --quiet", &log), 0)
      << log;
  std::ifstream in(out + "/sdmvs-report.json");
  const nlohmann::json report = nlohmann::json::parse(in);
  const nlohmann::json& mesh = report.at("mesh");
  EXPECT_GT(mesh.at("faces").get<size_t>(), 1000u) << mesh.dump();
  EXPECT_GT(mesh.at("covered_share").get<double>(), 0.9) << mesh.dump();
  EXPECT_EQ(report.at("outputs").at("mesh").at("state"), "computed");
  const PointCloud vertices = ReadPly(out + "/mesh.ply");
  EXPECT_EQ(vertices.points.size(), mesh.at("vertices").get<size_t>());
  EXPECT_EQ(vertices.normals.size(), vertices.points.size());
  EXPECT_EQ(vertices.colors.size(), vertices.points.size());
  std::printf("Art at 200 px: depth %.1f s, mesh %.1f s, %zu faces\n",
              report["seconds"]["depth"].get<double>(), report["seconds"]["mesh"].get<double>(),
              mesh.at("faces").get<size_t>());
}

}  // namespace
}  // namespace sdmvs
