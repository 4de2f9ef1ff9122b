// Sky in the fused cloud of a synthetic outdoor scene (sdmvs-synth --backdrop sky): a textured
// room open above walls 1.2 units high, so that every view sees an untextured sky above the
// walls' top edge. Its ground truth says which reference pixels see sky (GT depth 0). With
// --Fusion.sky remove (the default) the points on sky pixels must nearly vanish, and the points
// on surfaces must stay.
#include <gtest/gtest.h>

#include "sdmvs/eval/cloud_eval.h"
#include "sdmvs/eval/sky_share.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/fusion/fusion.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "test_support.h"

namespace sdmvs {
namespace {

TEST(Sky, FusionRemovesTheSkyAndKeepsTheSurfaces) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string dir = test::TempDir();
  SynthOptions synth;
  synth.backdrop = "sky";
  synth.num_views = 5;
  synth.width = 200;
  synth.height = 150;
  synth.supersample = 2;
  synth.gt_surface_points = 20000;
  synth.num_sparse_points = 400;
  WriteSyntheticScene(RenderSyntheticScene(synth), dir);

  const Workspace workspace = LoadWorkspace(dir, WorkspaceOptions());
  PatchMatchOptions patch_match;
  patch_match.num_iterations = 3;
  patch_match.num_geom_passes = 1;
  patch_match.num_geom_iterations = 2;
  RunDepthStage(workspace, patch_match, test::QuietDepthStage());

  SkyShare share[2];
  size_t sky_pixels = 0;
  for (const bool remove : {false, true}) {
    FusionOptions fusion;
    fusion.sky = remove ? "remove" : "keep";
    const FusionReport report = RunFusion(workspace, fusion, /*overwrite=*/true);
    if (remove) sky_pixels = report.sky_pixels;
    PointCloud cloud = ReadPly(workspace.FusedPath());
    cloud.visibility = ReadPlyVisibility(workspace.FusedPath() + ".vis");
    share[remove] = MeasureSkyShare(workspace, cloud, dir + "/gt");
    std::printf("--Fusion.sky %s: %s\n", fusion.sky.c_str(), share[remove].Describe().c_str());
  }
  const SkyShare& keep = share[0];
  const SkyShare& removed = share[1];
  EXPECT_GT(sky_pixels, 5u * 200 * 150 / 20);  // each view sees some sky
  // Kept, the sky along the walls' top edge makes points (they take the walls' depth).
  ASSERT_GT(keep.gt_sky, 50);
  // Removed: under a fifth of them stay (the pixels right at the edge, whose colour is a blend),
  // and the points on surfaces stay within 0.5 %.
  EXPECT_LT(removed.gt_sky * 5, keep.gt_sky);
  EXPECT_GE(removed.gt_surface * 200, keep.gt_surface * 199);
}

}  // namespace
}  // namespace sdmvs
