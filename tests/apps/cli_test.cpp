// The sdmvs binary as a user meets it: exit codes (0 ok, 1 runtime error, 2 usage error),
// one-line "error: ..." messages, --config semantics, and a tiny end-to-end run.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sdmvs/io/ply.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

struct Result {
  int code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Runs sdmvs with `args` (already shell-quoted where needed) from folder `dir`.
Result Sdmvs(const std::string& args, const std::string& dir) {
  Result result;
  const std::string out = dir + "/stdout.txt", err = dir + "/stderr.txt";
  // Parenthesised: RunCommand appends 2>&1, which must not undo our stderr redirection.
  const std::string command = "(cd '" + dir + "' && '" + test::BinaryPath("sdmvs") + "' " + args +
                              " >'" + out + "' 2>'" + err + "')";
  result.code = test::RunCommand(command, nullptr);
  result.out = ReadText(out);
  result.err = ReadText(err);
  return result;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    SDMVS_SKIP_IF_MISSING(!fs::exists(test::BinaryPath("sdmvs")), "sdmvs is not built");
    dir_ = test::TempDir();
  }
  std::string dir_;
};

// The error goes to stderr, on one line, prefixed "error: ".
void ExpectOneLineError(const Result& r, const std::string& expected) {
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
}

TEST_F(Cli, Version) {
  const Result r = Sdmvs("version", dir_);
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out, std::string("sdmvs ") + SDMVS_VERSION + "\n");
}

TEST_F(Cli, HelpListsSubcommandsAndOptions) {
  Result r = Sdmvs("help", dir_);
  EXPECT_EQ(r.code, 0);
  // The top-level help (not the help of `help`): every subcommand with its description.
  EXPECT_EQ(r.out.find("Usage: sdmvs help"), std::string::npos) << r.out;
  for (const char* line : {"fuse existing depth maps into fused.ply", "print the version",
                           "list the OpenCL devices"}) {
    EXPECT_NE(r.out.find(line), std::string::npos) << line << "\n" << r.out;
  }
  // An example from photos, through COLMAP's undistorter.
  EXPECT_NE(r.out.find("colmap image_undistorter"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sdmvs run scene --output_path out"), std::string::npos) << r.out;
  r = Sdmvs("help run", dir_);
  EXPECT_EQ(r.code, 0);
  for (const char* flag : {"--PatchMatch.window_radius", "--Fusion.min_consistent", "--views",
                           "--config", "--device", "--max_image_size", "--verbose"}) {
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
  }
  EXPECT_NE(r.out.find("Usage: sdmvs run [OPTIONS] workspace"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("colmap image_undistorter"), std::string::npos) << r.out;
  const Result run_help = Sdmvs("run --help", dir_);
  EXPECT_EQ(run_help.code, 0);
  EXPECT_EQ(run_help.out, r.out);  // `help run` and `run --help` say the same
  r = Sdmvs("fuse --help", dir_);
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out.find("--PatchMatch."), std::string::npos);  // fuse has no PatchMatch flags
}

TEST_F(Cli, UsageErrorsExitTwo) {
  Result r = Sdmvs("", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "subcommand");
  r = Sdmvs("frobnicate", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "unknown subcommand 'frobnicate': allowed values are run, depth, fuse");
  r = Sdmvs("run ws --no_such_flag", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "--no_such_flag");
  r = Sdmvs("run ws --PatchMatch.refine foo", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "--PatchMatch.refine 'foo': allowed values are none, gipuma, acmmp, spherical");
  r = Sdmvs("run ws --PatchMatch.window_radius abc", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "--PatchMatch.window_radius");
  r = Sdmvs("fuse ws --Fusion.input_type both", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "--Fusion.input_type 'both': allowed values are geometric, photometric");
  r = Sdmvs("depth ws --views 4", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "--views '4': expected i:j");
  r = Sdmvs("depth ws --views 4:2", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "--views '4:2'");
  r = Sdmvs("depth", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "workspace");
  EXPECT_EQ(r.out, "");
}

TEST_F(Cli, MistypedFlagGetsTheClosestOne) {
  Result r = Sdmvs("run ws --max_imagesize 1000", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "unknown option '--max_imagesize': did you mean '--max_image_size'? "
                        "(see 'sdmvs run --help')");
  r = Sdmvs("fuse ws --Fusion.min_consistant=3", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "did you mean '--Fusion.min_consistent'?");
  // Nothing close: CLI11's own message.
  r = Sdmvs("run ws --frobnicate", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "--frobnicate");
  EXPECT_EQ(r.err.find("did you mean"), std::string::npos) << r.err;
}

TEST_F(Cli, RuntimeErrorsExitOne) {
  const Result r = Sdmvs("fuse does_not_exist --quiet", dir_);
  EXPECT_EQ(r.code, 1);
  ExpectOneLineError(r, "does_not_exist");
}

TEST_F(Cli, ConfigErrorsNameFileAndLine) {
  WriteText(dir_ + "/bad_value.ini", "# options\n[PatchMatch]\nrefine = foo\n");
  Result r = Sdmvs("run ws --config bad_value.ini", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "bad_value.ini:3: --PatchMatch.refine 'foo': allowed values are none, gipuma, acmmp, spherical");

  WriteText(dir_ + "/unknown_key.ini", "[Fusion]\n\nbogus = 1\n");
  r = Sdmvs("fuse ws --config unknown_key.ini", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "unknown_key.ini:3: unknown option 'bogus' in [Fusion]");

  WriteText(dir_ + "/bad_number.ini", "[PatchMatch]\nwindow_radius = five\n");
  r = Sdmvs("depth ws --config bad_number.ini", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "bad_number.ini:2: ");
  EXPECT_NE(r.err.find("--PatchMatch.window_radius"), std::string::npos) << r.err;

  WriteText(dir_ + "/bad_section.ini", "[Patchmatch]\nrefine = none\n");
  r = Sdmvs("depth ws --config bad_section.ini", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "bad_section.ini:2: unknown section [Patchmatch]");

  WriteText(dir_ + "/syntax.ini", "[general]\nmax_image_size 640\n");
  r = Sdmvs("depth ws --config syntax.ini", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "syntax.ini:2: expected 'key = value'");

  r = Sdmvs("depth ws --config missing.ini", dir_);
  EXPECT_EQ(r.code, 2);
  ExpectOneLineError(r, "missing.ini");
}

TEST_F(Cli, CommandLineWinsOverConfig) {
  // The banner prints the options in force before the (missing) workspace is read.
  WriteText(dir_ + "/c.ini",
            "[general]\nmax_src_images = 7\n"
            "[PatchMatch]\nwindow_radius = 7   # ignored by fuse, which has no PatchMatch flags\n"
            "[Fusion]\nmin_consistent = 4\nmax_depth_diff = 0.02\n");
  const Result r = Sdmvs("fuse ws --config c.ini --Fusion.min_consistent 3 --verbose", dir_);
  EXPECT_EQ(r.code, 1);  // no workspace
  EXPECT_NE(r.out.find("min_consistent = 3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("max_depth_diff = 0.02"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("max_src_images = 7"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("window_radius"), std::string::npos) << r.out;
}

TEST_F(Cli, VerboseBannerIsAValidConfig) {
  // Options changed from their defaults on the command line come back through the banner.
  Result r = Sdmvs("run ws --max_image_size 640 --PatchMatch.refine none --PatchMatch.filter false"
                   " --Fusion.max_normal_error 12.5 --device cpu --verbose",
                   dir_);
  const size_t begin = r.out.find("[general]");
  const size_t end = r.out.find("workspace: ");
  ASSERT_NE(begin, std::string::npos) << r.out;
  const std::string banner_options =
      r.out.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
  WriteText(dir_ + "/banner.ini", banner_options);
  r = Sdmvs("run ws --config banner.ini --verbose", dir_);
  EXPECT_EQ(r.code, 1) << r.err;  // the options are fine; the workspace is missing
  EXPECT_NE(r.out.find("  max_image_size = 640\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  refine = none\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  filter = false\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  max_normal_error = 12.5\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  device = cpu\n"), std::string::npos) << r.out;
}

TEST_F(Cli, Devices) {
  const Result r = Sdmvs("devices", dir_);
  if (test::TestDevices().empty()) {
    EXPECT_EQ(r.code, 1);
    ExpectOneLineError(r, "no OpenCL device found; install pocl-opencl-icd");
    return;
  }
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("0:0"), std::string::npos) << r.out;
}

TEST_F(Cli, RunFuseAndResumeOnATinyScene) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  SynthOptions synth;
  synth.num_views = 3;
  synth.width = 96;
  synth.height = 72;
  synth.supersample = 1;
  synth.gt_surface_points = 100;
  synth.num_sparse_points = 300;
  WriteSyntheticScene(RenderSyntheticScene(synth), dir_ + "/ws");
  const std::string fast_depth =
      " --PatchMatch.num_iterations 1 --PatchMatch.num_geom_passes 1"
      " --PatchMatch.num_geom_iterations 1";
  const std::string fast = fast_depth + " --Fusion.min_consistent 1";

  Result r = Sdmvs("run ws --output_path out" + fast, dir_);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_EQ(r.out.rfind(std::string("sdmvs ") + SDMVS_VERSION + "\n", 0), 0u) << r.out;
  EXPECT_NE(r.out.find("device: "), std::string::npos);
  // A short banner: at most 12 lines before the first view; the options go to run.info.
  const size_t first_view = r.out.find("[1/6] depth ");
  ASSERT_NE(first_view, std::string::npos) << r.out;
  const std::string banner = r.out.substr(0, first_view);
  EXPECT_LE(std::count(banner.begin(), banner.end(), '\n'), 12) << banner;
  EXPECT_NE(banner.find("method: acmmp, preset default (every option in force: out/run.info"),
            std::string::npos)
      << banner;
  EXPECT_EQ(banner.find("[PatchMatch]"), std::string::npos) << banner;
  const std::string run_info = ReadText(dir_ + "/out/run.info");
  EXPECT_NE(run_info.find("[PatchMatch]\n"), std::string::npos) << run_info;
  EXPECT_NE(run_info.find("  num_iterations = 1\n"), std::string::npos) << run_info;
  EXPECT_NE(run_info.find("  min_consistent = 1\n"), std::string::npos) << run_info;
  EXPECT_NE(run_info.find("[Mesh]\n"), std::string::npos) << run_info;
  // The output folder is a COLMAP workspace, and report.html is there.
  EXPECT_TRUE(fs::exists(dir_ + "/out/stereo/fusion.cfg"));
  EXPECT_TRUE(fs::exists(dir_ + "/out/sparse/images.bin"));
  EXPECT_NE(r.out.find("report.html: out/report.html"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir_ + "/out/report.html"));
  EXPECT_NE(r.out.find("[6/6] depth "), std::string::npos) << r.out;  // 3 views x 2 passes
  const PointCloud cloud = ReadPly(dir_ + "/out/fused.ply");
  EXPECT_GT(cloud.points.size(), 1000u);
  EXPECT_EQ(ReadPlyVisibility(dir_ + "/out/fused.ply.vis").size(), cloud.points.size());
  EXPECT_NE(r.out.find("fused.ply: out/fused.ply (" + std::to_string(cloud.points.size()) +
                       " points"),
            std::string::npos)
      << r.out;
  const nlohmann::json report = nlohmann::json::parse(ReadText(dir_ + "/out/sdmvs-report.json"));
  EXPECT_EQ(report["version"], SDMVS_VERSION);
  EXPECT_EQ(report["points"], cloud.points.size());
  EXPECT_EQ(report["options"]["PatchMatch"]["num_iterations"], 1);
  EXPECT_EQ(report["options"]["PatchMatch"]["weight_rp"], 0.2);
  EXPECT_EQ(report["options"]["Fusion"]["min_consistent"], 1);
  EXPECT_GT(report["seconds"]["depth"].get<double>(), 0);
  EXPECT_EQ(report["depth"]["views_computed"], 6);
  // Fusion kept only the points inside the sparse points' box (region_of_interest.h).
  EXPECT_NE(r.out.find("roi: fused points kept inside "), std::string::npos) << r.out;
  ASSERT_EQ(report["roi"]["source"], "sparse");
  for (const Eigen::Vector3f& p : cloud.points) {
    for (int a = 0; a < 3; ++a) {
      ASSERT_GE(p[a], report["roi"]["min"][a].get<double>());
      ASSERT_LE(p[a], report["roi"]["max"][a].get<double>());
    }
  }
  // Three views on an arc do not surround anything: the support plane test says so and keeps
  // every point (support_plane.h).
  ASSERT_TRUE(report["roi"].contains("support_plane")) << report["roi"].dump();
  EXPECT_EQ(report["roi"]["support_plane"]["removed"], false);
  EXPECT_EQ(report["roi"]["support_plane"]["object_centric"], false);
  EXPECT_NE(r.out.find("support plane: none removed ("), std::string::npos) << r.out;

  // Resume: nothing is recomputed; run.info is a valid --config for the same run.
  r = Sdmvs("run ws --output_path out --quiet --config out/run.info", dir_);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("0 view passes computed, 6 skipped"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("fused.ply exists, skipped"), std::string::npos) << r.out;

  // The same maps uncropped give more points, a box without margin fewer.
  r = Sdmvs("fuse ws --output_path out --overwrite --quiet --roi none --Fusion.min_consistent 1", dir_);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const size_t uncropped = ReadPly(dir_ + "/out/fused.ply").points.size();
  EXPECT_GE(uncropped, cloud.points.size());
  r = Sdmvs("fuse ws --output_path out --overwrite --quiet --roi_margin 0 --Fusion.min_consistent 1", dir_);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_LT(ReadPly(dir_ + "/out/fused.ply").points.size(), cloud.points.size());
  r = Sdmvs("fuse ws --output_path out --overwrite --quiet --support_plane flat", dir_);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("--support_plane must be one of auto, remove, keep"), std::string::npos) << r.err;

  // Re-fusing with a stricter rule gives fewer points; only fused.ply changes.
  r = Sdmvs("fuse ws --output_path out --overwrite --Fusion.min_consistent 2", dir_);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_LT(ReadPly(dir_ + "/out/fused.ply").points.size(), cloud.points.size());

  // Sharding as the README describes it: every shard runs the photometric pass first
  // (num_geom_passes 0), then each geometric pass in a later round. A shard does not fuse.
  const std::string photometric =
      " --quiet --PatchMatch.num_iterations 1 --PatchMatch.num_geom_passes 0";
  r = Sdmvs("run ws --output_path out2 --views 0:1" + photometric, dir_);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("fusion: skipped"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ + "/out2/fused.ply"));
  EXPECT_TRUE(fs::exists(dir_ + "/out2/stereo/depth_maps/view_00.png.photometric.bin"));
  EXPECT_FALSE(fs::exists(dir_ + "/out2/stereo/depth_maps/view_01.png.photometric.bin"));
  r = Sdmvs("depth ws --output_path out2 --views 1:" + photometric, dir_);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  r = Sdmvs("depth ws --output_path out2 --views 0:1 --quiet" + fast_depth, dir_);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("1 view passes computed, 1 skipped"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir_ + "/out2/stereo/depth_maps/view_00.png.geometric.bin"));
  EXPECT_FALSE(fs::exists(dir_ + "/out2/stereo/depth_maps/view_01.png.geometric.bin"));
}

// Output into a pipe is line-buffered: each line reaches the reader when it is printed. The
// test reads the run's stdout through a pipe and notes when each line arrives; cleanup,
// meshing and report.html take measurable time after fusion, so the fusion line must arrive
// that much earlier than the last line (with a block-buffered stdout, all of a short run's
// output arrives at once, when the run ends).
TEST_F(Cli, OutputReachesAPipeLineByLine) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  test::WriteTinySyntheticScene(dir_, "ws", 3, 96, 72);
  const std::string command = "cd '" + dir_ + "' && '" + test::BinaryPath("sdmvs") +
                              "' run ws --output_path out --PatchMatch.num_iterations 1"
                              " --PatchMatch.num_geom_passes 1 --PatchMatch.num_geom_iterations 1"
                              " --Fusion.min_consistent 1";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  using Clock = std::chrono::steady_clock;
  std::vector<std::pair<std::string, Clock::time_point>> lines;
  char buffer[4096];
  while (std::fgets(buffer, sizeof(buffer), pipe) != nullptr) lines.emplace_back(buffer, Clock::now());
  ASSERT_EQ(pclose(pipe), 0);
  auto arrival = [&](const std::string& prefix) {
    for (const auto& [line, time] : lines) {
      if (line.rfind(prefix, 0) == 0) return time;
    }
    ADD_FAILURE() << "no line starting with '" << prefix << "'";
    return Clock::time_point();
  };
  const double gap = std::chrono::duration<double>(arrival("total: ") - arrival("fused.ply: ")).count();
  const nlohmann::json report = nlohmann::json::parse(ReadText(dir_ + "/out/sdmvs-report.json"));
  const double after_fusion = report["seconds"]["clean"].get<double>() + report["seconds"]["mesh"].get<double>();
  std::printf("the fusion line arrived %.3f s before the last line; cleanup and meshing took %.3f s\n",
              gap, after_fusion);
  ASSERT_GT(after_fusion, 0.02) << "too fast to tell line-buffered from block-buffered output";
  EXPECT_GT(gap, 0.8 * after_fusion);
}

}  // namespace
}  // namespace sdmvs
