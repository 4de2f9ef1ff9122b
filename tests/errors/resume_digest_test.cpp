// Resume against digest records, through the sdmvs binary: a rerun reuses only the outputs made
// from the same inputs and options, recomputes what changed and everything made from it, and
// sdmvs-report.json says which outputs it computed, reused or left stale.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "child_process.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

class ResumeDigests : public ::testing::Test {
 protected:
  void SetUp() override {
    SDMVS_SKIP_IF_MISSING(!fs::exists(test::BinaryPath("sdmvs")), "sdmvs is not built");
    SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
    dir_ = test::TempDir();
    ws_ = test::WriteTinySyntheticScene(dir_, "synth", 3, 96, 72);  // enough points for a mesh
  }

  // `sdmvs run` into out/ with the fast schedule and `extra`; returns its report.
  nlohmann::json Run(const std::vector<std::string>& extra, std::string* log = nullptr) {
    std::vector<std::string> argv = {test::BinaryPath("sdmvs"), "run", ws_, "--output_path", dir_ + "/out",
                                     "--PatchMatch.num_iterations", "1", "--PatchMatch.num_geom_passes", "1",
                                     "--PatchMatch.num_geom_iterations", "1"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    test::ChildOptions options;
    const test::ChildResult r = test::RunChild(argv, options, dir_ + "/run" + std::to_string(++runs_));
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    if (log != nullptr) *log = r.out;
    for (const std::string& problem : test::IncompleteFiles(dir_ + "/out")) ADD_FAILURE() << problem;
    return nlohmann::json::parse(test::ReadFileText(dir_ + "/out/sdmvs-report.json"));
  }

  static std::string State(const nlohmann::json& report, const char* output) {
    return report["outputs"].contains(output) ? report["outputs"][output]["state"].get<std::string>() : "absent";
  }

  std::string dir_, ws_;
  int runs_ = 0;
};

TEST_F(ResumeDigests, ARerunRecomputesExactlyWhatItsOptionsAndInputsChange) {
  nlohmann::json r = Run({});
  EXPECT_EQ(r["outputs"]["depth"]["computed"], 6);
  for (const char* o : {"fused", "cleaned", "mesh"}) EXPECT_EQ(State(r, o), "computed") << o;
  const std::string mesh_bytes = test::ReadFileText(dir_ + "/out/mesh.ply");

  // The same command: everything is reused, and the report says so.
  r = Run({});
  EXPECT_EQ(r["outputs"]["depth"]["computed"], 0);
  EXPECT_EQ(r["outputs"]["depth"]["reused"], 6);
  for (const char* o : {"fused", "cleaned", "mesh"}) EXPECT_EQ(State(r, o), "reused") << o;
  EXPECT_EQ(test::ReadFileText(dir_ + "/out/mesh.ply"), mesh_bytes);

  // A PatchMatch option: every depth pass and everything below it.
  std::string log;
  r = Run({"--PatchMatch.window_radius", "3"}, &log);
  EXPECT_EQ(r["outputs"]["depth"]["computed"], 6);
  EXPECT_EQ(r["outputs"]["depth"]["stale_recomputed"], 6);
  EXPECT_NE(log.find("PatchMatch.window_radius 5 -> 3"), std::string::npos) << log;
  for (const char* o : {"fused", "cleaned", "mesh"}) EXPECT_EQ(State(r, o), "computed") << o;
  EXPECT_EQ(r["options"]["PatchMatch"]["window_radius"], 3);

  // A fusion option: the depth maps stay, the cloud and what is made from it do not.
  r = Run({"--PatchMatch.window_radius", "3", "--Fusion.min_consistent", "1"});
  EXPECT_EQ(r["outputs"]["depth"]["computed"], 0);
  EXPECT_EQ(State(r, "fused"), "computed");
  EXPECT_EQ(r["outputs"]["fused"]["differs"], "Fusion.min_consistent 2 -> 1");
  EXPECT_EQ(State(r, "cleaned"), "computed");
  EXPECT_EQ(State(r, "mesh"), "computed");

  // A cleanup option with --mesh false: mesh.ply stays as it was, and the report calls it stale.
  r = Run({"--PatchMatch.window_radius", "3", "--Fusion.min_consistent", "1", "--Cleanup.outlier_percent",
           "5", "--mesh", "false"});
  EXPECT_EQ(State(r, "fused"), "reused");
  EXPECT_EQ(State(r, "cleaned"), "computed");
  EXPECT_EQ(State(r, "mesh"), "stale");

  // An image replaced by another: its passes and those of the views it is a source of.
  cv::Mat image = cv::imread(ws_ + "/images/view_01.png");
  image.at<cv::Vec3b>(10, 10) = cv::Vec3b(255, 255, 255);
  ASSERT_TRUE(cv::imwrite(ws_ + "/images/view_01.png", image));
  r = Run({"--PatchMatch.window_radius", "3", "--Fusion.min_consistent", "1", "--Cleanup.outlier_percent", "5"});
  EXPECT_EQ(r["outputs"]["depth"]["computed"], 6) << "view_01 is a source of both others";
  for (const char* o : {"fused", "cleaned", "mesh"}) EXPECT_EQ(State(r, o), "computed") << o;

  // --overwrite recomputes everything even where the records match.
  r = Run({"--PatchMatch.window_radius", "3", "--Fusion.min_consistent", "1", "--Cleanup.outlier_percent", "5",
           "--overwrite"});
  EXPECT_EQ(r["outputs"]["depth"]["computed"], 6);
  EXPECT_EQ(State(r, "mesh"), "computed");
}

// An option that does not change the maps (--write_previews) reuses them.
TEST_F(ResumeDigests, OptionsThatCannotChangeAnOutputKeepIt) {
  Run({});
  const nlohmann::json r = Run({"--write_previews", "false", "--quiet", "--max_device_memory", "1G"});
  EXPECT_EQ(r["outputs"]["depth"]["computed"], 0);
  EXPECT_EQ(State(r, "mesh"), "reused");
}

}  // namespace
}  // namespace sdmvs
