// The geometry subcommands through the sdmvs binary: clean -> mesh -> eval, export-depth,
// eval --depth_maps, [Cleanup]/[Mesh] config sections, usage errors (exit code 2).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "sdmvs/geometry/surface.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/ply.h"
#include "sphere_samples.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

int Sdmvs(const std::string& args, std::string* output) {
  return test::RunCommand("'" + test::BinaryPath("sdmvs") + "' " + args, output);
}

class GeometryCli : public ::testing::Test {
 protected:
  void SetUp() override {
    SDMVS_SKIP_IF_MISSING(!fs::exists(test::BinaryPath("sdmvs")), "sdmvs is not built");
    ws_ = test::TempDir();
    PointCloud cloud;
    cloud.points = test::SampleSphere(6000, Eigen::Vector3f(0, 0, 1), 0.5f, 41, &cloud.normals);
    PointCloud gt;
    gt.points = test::SampleSphere(20000, Eigen::Vector3f(0, 0, 1), 0.5f, 42, nullptr);
    // A few far points for the cleanup to remove.
    for (int i = 0; i < 30; ++i) {
      cloud.points.emplace_back(3.0f + i, 0.0f, 0.0f);
      cloud.normals.emplace_back(0.0f, 0.0f, 1.0f);
    }
    WritePly(ws_ + "/fused.ply", cloud);
    WritePly(ws_ + "/gt.ply", gt);
  }
  std::string ws_;
};

TEST_F(GeometryCli, CleanMeshEval) {
  std::string out;
  ASSERT_EQ(Sdmvs("clean '" + ws_ + "' --quiet", &out), 0) << out;
  EXPECT_NE(out.find("outliers"), std::string::npos) << out;
  const PointCloud cleaned = ReadPly(ws_ + "/cleaned.ply");
  EXPECT_NEAR(static_cast<double>(cleaned.points.size()), 6030 * 0.98, 2.0);
  for (const auto& p : cleaned.points) ASSERT_LT(p.x(), 1.0f) << "the far points go first";

  ASSERT_EQ(Sdmvs("mesh '" + ws_ + "' --quiet --output '" + ws_ + "/mesh.off'", &out), 0) << out;
  const Mesh mesh = ReadMesh(ws_ + "/mesh.off");
  EXPECT_GT(mesh.faces.size(), 500u);

  ASSERT_EQ(Sdmvs("eval '" + ws_ + "/mesh.off' '" + ws_ + "/gt.ply' --tolerances 0.005,0.02", &out), 0)
      << out;
  std::ifstream in(ws_ + "/mesh.eval.json");
  ASSERT_TRUE(in.good()) << out;
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["per_tolerance"].size(), 2u);
  EXPECT_GT(j["per_tolerance"][1]["f1"].get<double>(), 0.95) << out;
}

TEST_F(GeometryCli, ConfigSectionsAndUsageErrors) {
  std::string out;
  {
    std::ofstream ini(ws_ + "/geometry.ini");
    ini << "[Cleanup]\noutlier_percent = 10\n[Mesh]\nmethod = advancing_front\n";
  }
  ASSERT_EQ(Sdmvs("clean '" + ws_ + "' --quiet --config '" + ws_ + "/geometry.ini'", &out), 0) << out;
  EXPECT_NEAR(static_cast<double>(ReadPly(ws_ + "/cleaned.ply").points.size()), 6030 * 0.9, 2.0);
  ASSERT_EQ(Sdmvs("mesh '" + ws_ + "' --config '" + ws_ + "/geometry.ini'", &out), 0) << out;
  EXPECT_NE(out.find("Mesh (advancing_front)"), std::string::npos) << out;

  EXPECT_EQ(Sdmvs("clean '" + ws_ + "' --Cleanup.estimate_normals sometimes", &out), 2);
  EXPECT_NE(out.find("--Cleanup.estimate_normals"), std::string::npos) << out;
  EXPECT_EQ(Sdmvs("mesh '" + ws_ + "' --Mesh.method cubes", &out), 2);
  EXPECT_EQ(Sdmvs("eval '" + ws_ + "/fused.ply'", &out), 2);
  EXPECT_EQ(Sdmvs("eval a b --tolerances 1,x", &out), 2);
  EXPECT_EQ(Sdmvs("export-depth '" + ws_ + "' --formats exr", &out), 1);  // checked by the library
  EXPECT_NE(out.find("--formats"), std::string::npos) << out;
  EXPECT_EQ(Sdmvs("mesh '" + ws_ + "' --input '" + ws_ + "/none.ply'", &out), 1);
}

TEST_F(GeometryCli, ExportDepthAndDepthEval) {
  DenseMap depth(30, 20, 1, 2.0f);
  DenseMap gt(30, 20, 1, 2.01f);  // +0.5 %
  WriteDenseMap(ws_ + "/stereo/depth_maps/v.png.geometric.bin", depth);
  WriteDenseMap(ws_ + "/gt/v.png.depth.bin", gt);
  std::string out;
  ASSERT_EQ(Sdmvs("export-depth '" + ws_ + "' --formats png16,pfm,npy,preview", &out), 0) << out;
  for (const char* f : {"v.png.depth.png", "v.png.depth.pfm", "v.png.depth.npy", "v.png.depth.preview.png"}) {
    EXPECT_TRUE(fs::is_regular_file(ws_ + "/stereo/export/" + f)) << f << "\n" << out;
  }
  ASSERT_EQ(Sdmvs("eval --depth_maps '" + ws_ + "'", &out), 0) << out;
  std::ifstream in(ws_ + "/depth_eval.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_DOUBLE_EQ(j[1]["within_1pct"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j[1]["within_2pct"].get<double>(), 1.0);
}

}  // namespace
}  // namespace sdmvs
