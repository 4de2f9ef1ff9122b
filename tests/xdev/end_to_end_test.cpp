// End to end: the whole depth stage (photometric pass, geometric pass reading the other views'
// previous maps, median filter, thresholded export) and fusion, run once on every OpenCL device
// present and once on the scalar C++ reference (--device reference), on a tiny synthetic scene;
// the final depth maps and fused clouds must meet the cross-device criteria of DESIGN §6:
// >= 99 % of the pixels valid on both within 0.5 % relative depth, validity differing in
// <= 0.5 % of the pixels, fused point counts within 1 %; and on a CPU device (PoCL), where the
// kernels compute the same bits as the twins, identical maps and point counts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "sdmvs/eval/depth_agreement.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/fusion/fusion.h"
#include "test_support.h"
#include "xdev_scene.h"

namespace sdmvs {
namespace {

struct RunResult {
  std::vector<DenseMap> depth;  // geometric maps per view
  size_t points = 0;
  double seconds = 0;           // depth stage
};

RunResult RunPipeline(const std::string& scene, const std::string& config, const std::string& device,
                      const PatchMatchOptions& options) {
  WorkspaceOptions wo;
  wo.max_src_images = 3;
  std::string name = device;
  for (char& c : name) {
    if (c == ':') c = '_';
  }
  wo.output_path = scene + "/" + config + "_" + name;
  const Workspace ws = LoadWorkspace(scene, wo);
  DepthStageOptions stage = test::QuietDepthStage(device);
  stage.overwrite = true;
  const DepthStageReport report = RunDepthStage(ws, options, stage);
  EXPECT_EQ(report.views_computed, static_cast<int>(ws.model.views.size()) * (options.num_geom_passes + 1));
  RunResult r;
  r.seconds = report.seconds;
  for (size_t v = 0; v < ws.model.views.size(); ++v) r.depth.push_back(ReadDenseMap(ws.DepthMapPath(v, "geometric")));
  r.points = RunFusion(ws, FusionOptions{}, true).num_points;
  return r;
}

void ExpectConsistent(const DeviceInfo& device, const std::string& label, const RunResult& a, const RunResult& b) {
  DepthAgreement all;
  for (size_t v = 0; v < a.depth.size(); ++v) all.Add(CompareDepthMaps(a.depth[v], b.depth[v], 0.005));
  const double point_diff = std::fabs(static_cast<double>(a.points) - static_cast<double>(b.points)) /
                            std::max<double>(1.0, std::max(a.points, b.points));
  std::printf("%s: valid %zu / %zu, within 0.5%% %.5f, validity differs %.5f, points %zu / %zu (%.4f), "
              "depth stage %.1f s / %.1f s\n",
              label.c_str(), all.valid_a, all.valid_b, all.WithinShare(), all.ValidityDiffShare(),
              a.points, b.points, point_diff, a.seconds, b.seconds);
  EXPECT_GT(all.valid_both, all.pixels / 2) << label;  // the comparison is about real depths
  EXPECT_GE(all.WithinShare(), 0.99) << label;
  EXPECT_LE(all.ValidityDiffShare(), 0.005) << label;
  EXPECT_LE(point_diff, 0.01) << label;
  if (device.type == "cpu") {
    // Same operations, same rounding (see step_agreement_test.cpp): bit-identical maps.
    EXPECT_EQ(all.within, all.valid_both) << label;
    EXPECT_EQ(all.validity_differs, 0u) << label;
    EXPECT_EQ(all.max_rel_diff, 0.0) << label;
    EXPECT_EQ(a.points, b.points) << label;
  }
}

void CompareWithReference(const std::string& name, int width, int height, const PatchMatchOptions& options) {
  const auto devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  const std::string dir = test::TempDir();
  test::SmallSyntheticWorkspace(dir, 4, width, height);
  const RunResult reference = RunPipeline(dir, name, "reference", options);
  for (const DeviceInfo& device : devices) {
    ExpectConsistent(device, name + " " + device.Id() + " vs reference", RunPipeline(dir, name, device.Id(), options),
                     reference);
  }
}

TEST(CrossDeviceEndToEnd, DefaultsAgreeWithTheReference) {
  CompareWithReference("defaults", 96, 72, test::FastOptions());
}

// The full SD-MVS switches cost ~4x per pixel (3 cost scales, 9 refinement candidates, SIFT for
// the EM pixels): a smaller scene keeps the suite short.
TEST(CrossDeviceEndToEnd, SdMvsAgreesWithTheReference) {
  CompareWithReference("sd-mvs", 64, 48, test::SdMvsOptions());
}

// --PatchMatch.planar_prior: two photometric runs, the prior term in every aggregated cost
// (init, propagation candidates, refinement) and the prior map read by the geometric pass.
TEST(CrossDeviceEndToEnd, PlanarPriorAgreesWithTheReference) {
  PatchMatchOptions options = test::FastOptions();
  options.planar_prior = true;
  CompareWithReference("planar-prior", 64, 48, options);
}

// The CLI takes --device reference: banner line, maps written, no OpenCL device needed.
TEST(CrossDeviceEndToEnd, CliRunsTheReferenceDevice) {
  const std::string dir = test::TempDir();
  test::SmallSyntheticWorkspace(dir, 4, 48, 36);
  std::string output;
  const int rc = test::RunCommand(test::BinaryPath("sdmvs") + " depth " + dir +
                                      " --device reference --PatchMatch.num_iterations 1"
                                      " --PatchMatch.num_geom_passes 0 --max_src_images 2",
                                  &output);
  ASSERT_EQ(rc, 0) << output;
  EXPECT_NE(output.find("device: reference"), std::string::npos) << output;
  WorkspaceOptions wo;
  const Workspace ws = LoadWorkspace(dir, wo);
  const DenseMap depth = ReadDenseMap(ws.DepthMapPath(0, "photometric"));
  EXPECT_EQ(depth.width, 48);
  size_t valid = 0;
  for (float d : depth.data) valid += d > 0;
  EXPECT_GT(valid, depth.data.size() / 2);
}

}  // namespace
}  // namespace sdmvs
