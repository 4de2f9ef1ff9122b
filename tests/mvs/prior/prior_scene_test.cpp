// End to end on a small synthetic textured scene (6 views, 160x120, exact GT): the depth stage
// with --PatchMatch.planar_prior must give more of the untextured GT pixels (11x11 gray std
// < 2, the black blobs and flat patches that a plain NCC cannot match) a depth within 1 %
// than without it, keep the textured pixels as good, and resume: a second run computes
// nothing, and a view whose prior file is gone is recomputed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "mvs/depth/pass_inputs.h"
#include "sdmvs/core/image.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "test_support.h"

namespace sdmvs {
namespace {

struct Shares {
  double untextured = 0, textured = 0;  // share within 1 % of the GT-valid pixels of each kind
  size_t untextured_pixels = 0;
};

Shares Measure(const Workspace& ws, const std::string& root) {
  size_t unt = 0, unt_ok = 0, tex = 0, tex_ok = 0;
  for (size_t v = 0; v < ws.model.views.size(); ++v) {
    const std::string name = ws.model.views[v].name;
    const DenseMap gt = ReadDenseMap(root + "/gt/" + name + ".depth.bin");
    const DenseMap depth = ReadDenseMap(ws.DepthMapPath(static_cast<int>(v), "geometric"));
    const Image image = LoadImage(ws.model.views[v].path);
    cv::Mat gray(image.height, image.width, CV_32F, const_cast<float*>(image.gray.data()));
    cv::Mat mean, sq;
    cv::blur(gray, mean, cv::Size(11, 11));
    cv::blur(gray.mul(gray), sq, cv::Size(11, 11));
    for (int y = 0; y < gt.height; ++y) {
      for (int x = 0; x < gt.width; ++x) {
        const float g = gt.At(x, y);
        if (!(g > 0)) continue;
        const float m = mean.at<float>(y, x);
        const bool flat = std::sqrt(std::max(sq.at<float>(y, x) - m * m, 0.0f)) < 2.0f;
        const float d = depth.At(x, y);
        const bool ok = d > 0 && std::fabs(d - g) < 0.01f * g;
        (flat ? unt : tex) += 1;
        (flat ? unt_ok : tex_ok) += ok;
      }
    }
  }
  Shares s;
  s.untextured = static_cast<double>(unt_ok) / std::max<size_t>(unt, 1);
  s.textured = static_cast<double>(tex_ok) / std::max<size_t>(tex, 1);
  s.untextured_pixels = unt;
  return s;
}

TEST(PlanarPriorScene, MoreUntexturedPixelsWithinOnePercentAndResume) {
  SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
  const std::string dir = test::TempDir();
  SynthOptions synth;
  synth.scene = "textured";
  synth.num_views = 6;
  synth.width = 160;
  synth.height = 120;
  synth.gt_surface_points = 1000;
  WriteSyntheticScene(RenderSyntheticScene(synth), dir);
  PatchMatchOptions options;
  options.num_iterations = 3;
  options.num_geom_passes = 1;
  options.num_geom_iterations = 2;
  options.seed = 3;
  const DepthStageOptions stage = test::QuietDepthStage();

  WorkspaceOptions wo;
  wo.max_src_images = 4;
  wo.output_path = dir + "/plain";
  const Workspace plain_ws = LoadWorkspace(dir, wo);
  RunDepthStage(plain_ws, options, stage);
  const Shares plain = Measure(plain_ws, dir);

  options.planar_prior = true;
  wo.output_path = dir + "/prior";
  const Workspace prior_ws = LoadWorkspace(dir, wo);
  const DepthStageReport report = RunDepthStage(prior_ws, options, stage);
  EXPECT_EQ(report.views_computed, 12);
  const Shares prior = Measure(prior_ws, dir);
  std::printf("untextured GT pixels %zu: within 1 %% %.3f without the prior, %.3f with; textured %.3f / %.3f\n",
              plain.untextured_pixels, plain.untextured, prior.untextured, plain.textured, prior.textured);
  EXPECT_GT(plain.untextured_pixels, 1000u);  // the scene has untextured areas to test on
  // Measured on PoCL: untextured 0.291 with the prior against 0.052 without (+0.24), textured
  // 0.841 both.
  // +0.15 leaves a third of the gain for other devices and rounding-level changes of the
  // search; the textured share may not drop by more than 1 point.
  EXPECT_GE(prior.untextured, plain.untextured + 0.15);
  EXPECT_GE(prior.textured, plain.textured - 0.01);

  // Resume: everything is done. Without view 2's prior its photometric pass is not done and
  // runs again (writing the same prior: one seed, deterministic); its geometric pass, planned
  // after that, finds the prior and its own maps and is skipped, as for any resumed pass.
  EXPECT_EQ(RunDepthStage(prior_ws, options, stage).views_computed, 0);
  const DenseMap before = ReadDenseMap(PriorMapPath(prior_ws, 2));
  std::filesystem::remove(PriorMapPath(prior_ws, 2));
  const DepthStageReport again = RunDepthStage(prior_ws, options, stage);
  EXPECT_EQ(again.views_computed, 1);
  EXPECT_EQ(ReadDenseMap(PriorMapPath(prior_ws, 2)).data, before.data);
}

}  // namespace
}  // namespace sdmvs
