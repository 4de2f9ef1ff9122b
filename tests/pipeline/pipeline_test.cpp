// End to end: depth stage + fusion through the library entry points the CLI calls, on
//  * a synthetic textured scene with exact GT (depth share within 1 %, fused-cloud accuracy
//    and completeness against the GT surface),
//  * the Middlebury temple at reduced size (smoke: runs, fused points mostly in the box),
//  * Middlebury Art at reduced size against its structured-light GT depth.
// Image sizes and iterations are small so the suite stays fast on 2 cores; the full-size
// numbers come from bench/. Thresholds sit below the values measured when the test was
// written (stated beside each) so that a real regression, not noise, trips them.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "sdmvs/eval/cloud_eval.h"
#include "sdmvs/eval/depth_eval.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/fusion/fusion.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "mvs/depth/pass_inputs.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

PatchMatchOptions TestOptions() {
  PatchMatchOptions o;
  o.num_iterations = 3;
  o.num_geom_passes = 1;
  o.num_geom_iterations = 2;
  o.seed = 3;
  return o;
}

// The synthetic textured scene of the GT tests: 6 views of 200x150.
void WriteTexturedScene(const std::string& dir, int gt_surface_points) {
  SynthOptions synth;
  synth.scene = "textured";
  synth.num_views = 6;
  synth.width = 200;
  synth.height = 150;
  synth.gt_surface_points = gt_surface_points;
  WriteSyntheticScene(RenderSyntheticScene(synth), dir);
}

TEST(Pipeline, SyntheticTexturedSceneMeetsGroundTruth) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string dir = test::TempDir();
  WriteTexturedScene(dir, 60000);

  WorkspaceOptions wo;
  const Workspace ws = LoadWorkspace(dir, wo);
  ASSERT_EQ(ws.model.views.size(), 6u);
  const DepthStageReport report = RunDepthStage(ws, TestOptions(), test::QuietDepthStage());
  EXPECT_EQ(report.views_computed, 12);
  EXPECT_GT(report.evaluations, 0);

  const auto depth = EvaluateDepthMaps(dir, "geometric");
  const DepthEvalResult& all = depth.back();
  std::printf("synthetic 200x150: any depth %.3f, within 1%% %.3f, within 2%% %.3f\n",
              all.valid_share, all.within_1pct, all.within_2pct);
  // Measured 2026-12-12: within 1 % = 0.86 (untextured patches and occlusion borders fail).
  EXPECT_GE(all.within_1pct, 0.78);
  EXPECT_GE(all.within_1pct_of_estimated, 0.88);

  FusionOptions fo;
  const FusionReport fused = RunFusion(ws, fo, false);
  ASSERT_GT(fused.num_points, 10000u);
  const PointCloud cloud = ReadPly(ws.FusedPath());
  const PointCloud gt = ReadPly(dir + "/gt/surface.ply");
  CloudEvalOptions eo;
  eo.tolerances = {0.02, 0.05};  // scene units; the scene is ~8 units across, depth 2-7
  const CloudEvalResult eval = EvaluateCloud(cloud.points, gt.points, eo);
  std::printf("fused %zu points: accuracy %.3f / %.3f, completeness %.3f / %.3f at 0.02 / 0.05\n",
              cloud.points.size(), eval.per_tolerance[0].accuracy, eval.per_tolerance[1].accuracy,
              eval.per_tolerance[0].completeness, eval.per_tolerance[1].completeness);
  EXPECT_GE(eval.per_tolerance[1].accuracy, 0.9);

  // Resume: a second run finds every output valid and computes nothing.
  const DepthStageReport again = RunDepthStage(ws, TestOptions(), test::QuietDepthStage());
  EXPECT_EQ(again.views_computed, 0);
  EXPECT_EQ(again.views_skipped, 12);
}

// Coarse to fine (--PatchMatch.photometric_scale 2): the photometric pass at half size, then a
// photometric pass at the working size from its planes, then a geometric one. Only the coarse
// pass's intermediate maps are small; the maps against the GT are about as good as the
// full-size schedule's; a resumed run computes nothing.
TEST(Pipeline, CoarseToFineStartsTheGeometricPassFromTheCoarsePlanes) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string dir = test::TempDir();
  WriteTexturedScene(dir, 1000);
  const Workspace ws = LoadWorkspace(dir, WorkspaceOptions());
  PatchMatchOptions options = TestOptions();
  options.photometric_scale = "2";
  options.num_geom_passes = 2;
  options.num_geom_iterations = 1;
  const DepthStageReport report = RunDepthStage(ws, options, test::QuietDepthStage());
  EXPECT_EQ(report.views_computed, 18);
  const DenseMap coarse = ReadDenseMap(IntermediateMapPath(ws, 2, 0));
  EXPECT_EQ(coarse.width, 100);
  EXPECT_EQ(coarse.height, 75);
  for (const std::string kind : {"photometric", "geometric"}) {
    const DenseMap map = ReadDenseMap(ws.DepthMapPath(2, kind));
    EXPECT_EQ(map.width, 200) << kind;
    EXPECT_EQ(map.height, 150) << kind;
  }

  const DepthEvalResult all = EvaluateDepthMaps(dir, "geometric").back();
  std::printf("synthetic 200x150, photometric pass at 100x75: any depth %.3f, within 1%% %.3f\n",
              all.valid_share, all.within_1pct);
  // Measured 2026-12-21: within 1 % = 0.835 (the full-size schedule above, 3 + 2 sweeps at
  // full size: 0.842); with the working-size pass started from random planes instead of the
  // coarse ones 0.811. The bound sits between the two; tests/mvs/pass_inputs_test.cpp checks
  // the hand-over itself.
  EXPECT_GE(all.within_1pct, 0.825);

  const DepthStageReport again = RunDepthStage(ws, options, test::QuietDepthStage());
  EXPECT_EQ(again.views_computed, 0);
  EXPECT_EQ(again.views_skipped, 18);
}

TEST(Pipeline, SameSeedGivesByteIdenticalDepthMaps) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string dir = test::TempDir();
  SynthOptions synth;
  synth.num_views = 5;
  synth.width = 96;
  synth.height = 72;
  synth.gt_surface_points = 1000;
  WriteSyntheticScene(RenderSyntheticScene(synth), dir);
  std::vector<std::string> runs;
  for (int run = 0; run < 2; ++run) {
    WorkspaceOptions wo;
    wo.output_path = dir + "/run" + std::to_string(run);
    const Workspace ws = LoadWorkspace(dir, wo);
    RunDepthStage(ws, TestOptions(), test::QuietDepthStage());
    runs.push_back(ws.DepthMapPath(2, "geometric"));
  }
  auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string a = bytes(runs[0]), b = bytes(runs[1]);
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "two runs with one seed differ";
}

TEST(Pipeline, TempleSmokeAtReducedSize) {
  const std::string data = test::SharedDataDir();
  SDMVS_SKIP_IF_MISSING(data.empty(), "../shared/data absent");
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  WorkspaceOptions wo;
  wo.output_path = test::TempDir();
  wo.max_image_size = 160;
  wo.max_src_images = 4;
  Workspace ws = LoadWorkspace(data + "/middlebury_templeSparseRing", wo);
  // Four consecutive views of the ring keep the test short.
  ws.model.views.resize(16);
  DepthStageOptions stage = test::QuietDepthStage();
  stage.view_begin = 0;
  stage.view_end = 4;
  PatchMatchOptions o = TestOptions();
  o.num_geom_passes = 0;
  const DepthStageReport report = RunDepthStage(ws, o, stage);
  EXPECT_EQ(report.views_computed, 4);
  for (int v = 0; v < 4; ++v) {
    const DenseMap depth = ReadDenseMap(ws.DepthMapPath(v, "photometric"));
    EXPECT_EQ(depth.width, 160);
    EXPECT_EQ(depth.height, 120);
    size_t valid = 0, in_range = 0;
    for (float d : depth.data) {
      valid += d > 0;
      in_range += d > 0.45f && d < 0.7f;  // the object lies at 0.52-0.62 m in every view
    }
    EXPECT_GT(valid, depth.data.size() / 10) << ws.model.views[v].name;
    EXPECT_GT(in_range, valid / 2) << ws.model.views[v].name;
  }
}

TEST(Pipeline, MiddleburyArtAgainstStructuredLightGroundTruth) {
  const std::string data = test::SharedDataDir();
  SDMVS_SKIP_IF_MISSING(data.empty(), "../shared/data absent");
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string root = data + "/middlebury2005_Art_halfsize";
  WorkspaceOptions wo;
  wo.output_path = test::TempDir();
  wo.max_image_size = 240;
  wo.max_src_images = 4;
  const Workspace ws = LoadWorkspace(root, wo);
  DepthStageOptions stage = test::QuietDepthStage();
  // view1 (index 1) needs its sources' photometric maps for the geometric pass.
  const DepthStageReport report = RunDepthStage(ws, TestOptions(), stage);
  EXPECT_EQ(report.views_computed, 14);
  const auto results = EvaluateDepthMaps(root, "geometric", wo.output_path);
  const DepthEvalResult& all = results.back();
  std::printf("Art at 240 px: any depth %.3f, within 1%% %.3f, within 2%% %.3f\n", all.valid_share,
              all.within_1pct, all.within_2pct);
  // Measured 2026-12-12 at this size: see the closing note; thresholds leave a margin.
  EXPECT_GE(all.within_2pct, 0.45);
  EXPECT_GE(all.valid_share, 0.6);
}

}  // namespace
}  // namespace sdmvs
