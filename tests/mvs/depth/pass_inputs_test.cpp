// PassInputs under the coarse-to-fine schedule (--PatchMatch.photometric_scale 2): pass 0 reads
// half-size cameras and images; pass 1 is photometric at the working size and starts from pass
// 0's planes carried up (no source depths); pass 2 is geometric and reads the sources' pass-1
// maps. Without the option (auto, on images below a megapixel) every pass is at the working
// size and pass 1 is geometric. ResolvePhotometricScale: what auto picks for which sizes.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "mvs/depth/pass_inputs.h"
#include "sdmvs/core/error.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/em/reliable_pixels.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "test_support.h"

namespace sdmvs {
namespace {

Workspace SmallScene(const std::string& dir, int width = 64, int height = 48) {
  SynthOptions synth;
  synth.num_views = 4;
  synth.width = width;
  synth.height = height;
  synth.gt_surface_points = 100;
  WriteSyntheticScene(RenderSyntheticScene(synth), dir);
  WorkspaceOptions wo;
  wo.max_src_images = 2;
  return LoadWorkspace(dir, wo);
}

// Pass maps of every view at the pass's size: a fronto-parallel plane at depth 3 + view, with a
// normal that tells the pixels apart (so a wrong mapping of coarse to fine pixels shows).
void WritePassMaps(const Workspace& ws, int pass, const PatchMatchOptions& options) {
  for (size_t v = 0; v < ws.model.views.size(); ++v) {
    const Camera c = PassCamera(ws, static_cast<int>(v), pass, options);
    DenseMap map(c.width, c.height, 5);
    for (int y = 0; y < c.height; ++y) {
      for (int x = 0; x < c.width; ++x) {
        map.At(x, y, 0) = 3.0f + v;
        map.At(x, y, 1) = 0.001f * x;
        map.At(x, y, 2) = 0.001f * y;
        map.At(x, y, 3) = -1.0f;
        map.At(x, y, 4) = 0.5f;
      }
    }
    WriteDenseMap(IntermediateMapPath(ws, static_cast<int>(v), pass), map);
  }
}

TEST(PassInputs, CoarseToFineSchedule) {
  const std::string dir = test::TempDir();
  const Workspace ws = SmallScene(dir);
  PatchMatchOptions options;
  options.photometric_scale = "2";
  options.num_geom_passes = 2;
  ASSERT_EQ(options.NumPhotometricPasses(), 2);
  PassInputs inputs(ws, options, SegmentationOptions{});

  const PatchMatchInput coarse = inputs.Input(1, 0);
  EXPECT_EQ(coarse.ref.camera.width, 32);
  EXPECT_EQ(coarse.ref.camera.height, 24);
  EXPECT_NEAR(coarse.ref.camera.fx(), 0.5 * ws.model.views[1].camera.fx(), 1e-9);
  EXPECT_FALSE(coarse.geometric);
  EXPECT_EQ(coarse.init, nullptr);
  ASSERT_EQ(coarse.sources.size(), 2u);
  for (const PatchMatchView& s : coarse.sources) {
    EXPECT_EQ(s.camera.width, 32);
    EXPECT_EQ(s.depth, nullptr);
  }
  // The coarse image is the working image area-averaged: compare one 2x2 block.
  const Image full = LoadViewImage(ws, 1);
  const float block = 0.25f * (full.gray[10 * 64 + 20] + full.gray[10 * 64 + 21] +
                               full.gray[11 * 64 + 20] + full.gray[11 * 64 + 21]);
  EXPECT_NEAR(coarse.ref.gray[5 * 32 + 10], block, 1e-3f);

  WritePassMaps(ws, 0, options);
  const PatchMatchInput fine = inputs.Input(1, 1);
  EXPECT_EQ(fine.ref.camera.width, 64);
  EXPECT_EQ(fine.ref.camera.height, 48);
  EXPECT_FALSE(fine.geometric) << "pass 1 matches photometrically after a coarse pass";
  ASSERT_NE(fine.init, nullptr);
  ASSERT_EQ(fine.init->width, 64);
  ASSERT_EQ(fine.init->height, 48);
  for (int y = 0; y < 48; y += 7) {
    for (int x = 0; x < 64; x += 5) {
      EXPECT_FLOAT_EQ(fine.init->At(x, y, 1), 0.001f * (x / 2)) << x << "," << y;
      EXPECT_FLOAT_EQ(fine.init->At(x, y, 2), 0.001f * (y / 2)) << x << "," << y;
      EXPECT_GT(fine.init->At(x, y, 0), 3.9f);  // view 1's plane, depth 4 near the centre
      EXPECT_LT(fine.init->At(x, y, 0), 4.1f);
    }
  }
  for (const PatchMatchView& s : fine.sources) {
    EXPECT_EQ(s.camera.width, 64);
    EXPECT_EQ(s.depth, nullptr);
  }

  WritePassMaps(ws, 1, options);
  const PatchMatchInput geometric = inputs.Input(1, 2);
  EXPECT_TRUE(geometric.geometric);
  for (size_t k = 0; k < geometric.sources.size(); ++k) {
    ASSERT_NE(geometric.sources[k].depth, nullptr);
    EXPECT_EQ(geometric.sources[k].depth->width, 64);
    EXPECT_FLOAT_EQ(geometric.sources[k].depth->At(3, 3, 0), 3.0f + ws.problems[1].srcs[k]);
  }
}

// The default (auto) on 64x48 images is no coarse pass; PassInputs resolves auto itself.
TEST(PassInputs, WithoutTheOptionEveryPassIsAtTheWorkingSize) {
  const std::string dir = test::TempDir();
  const Workspace ws = SmallScene(dir);
  const PatchMatchOptions options = ResolvePhotometricScale(ws.model, PatchMatchOptions());
  EXPECT_EQ(options.photometric_scale, "1");
  EXPECT_EQ(options.NumPhotometricPasses(), 1);
  PassInputs inputs(ws, PatchMatchOptions(), SegmentationOptions{});
  EXPECT_EQ(inputs.Input(2, 0).ref.camera.width, 64);
  WritePassMaps(ws, 0, options);
  const PatchMatchInput in = inputs.Input(2, 1);
  EXPECT_TRUE(in.geometric);
  ASSERT_NE(in.init, nullptr);
  EXPECT_EQ(in.init->width, 64);
  EXPECT_FLOAT_EQ(in.init->At(7, 5, 1), 0.007f);
  ASSERT_FALSE(in.sources.empty());
  EXPECT_NE(in.sources[0].depth, nullptr);
}

// The M-step's reliable pixels of each view: SIFT features come from a cache shared by the
// references (each image detected once), and must be what matching the view's own images gives.
TEST(PassInputs, ReliablePixelsFromCachedFeaturesAreTheImagesOwn) {
  const std::string dir = test::TempDir();
  const Workspace ws = SmallScene(dir, 200, 150);
  PatchMatchOptions em;
  em.em = "on";
  const PatchMatchOptions options = ResolvePhotometricScale(ws.model, em);
  WritePassMaps(ws, 0, options);
  PassInputs inputs(ws, options, SegmentationOptions{});
  size_t total = 0;
  for (int view = 0; view < static_cast<int>(ws.model.views.size()); ++view) {
    const PatchMatchInput in = inputs.Input(view, 1);
    ASSERT_NE(in.em_pixels, nullptr);
    std::vector<Image> images;
    std::vector<Camera> cams;
    for (int s : ws.problems[view].srcs) {
      images.push_back(LoadViewImage(ws, s));
      cams.push_back(ws.model.views[s].camera);
    }
    std::vector<const Image*> sources;
    for (const Image& image : images) sources.push_back(&image);
    EXPECT_EQ(*in.em_pixels, ReliablePixels(LoadViewImage(ws, view), ws.model.views[view].camera,
                                            sources, cams, EmOptions()))
        << "view " << view;
    total += in.em_pixels->size();
  }
  EXPECT_GT(total, 40u);
}

// A pass-0 map left from a run without the option (working size) is refused by name, not
// silently upsampled from the wrong size.
TEST(PassInputs, StaleFullSizePassMapsAreRefused) {
  const std::string dir = test::TempDir();
  const Workspace ws = SmallScene(dir);
  PatchMatchOptions without;
  without.photometric_scale = "1";
  WritePassMaps(ws, 0, without);
  PatchMatchOptions options;
  options.photometric_scale = "2";
  options.num_geom_passes = 1;
  PassInputs inputs(ws, options, SegmentationOptions{});
  try {
    inputs.Input(1, 1);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(".pass0.bin' does not match view"), std::string::npos) << message;
    EXPECT_NE(message.find("photometric_scale"), std::string::npos) << message;
  }
}

Model ModelOfSizes(const std::vector<std::array<int, 2>>& sizes) {
  Model model;
  for (const auto& [width, height] : sizes) {
    View view;
    view.camera.width = width;
    view.camera.height = height;
    model.views.push_back(view);
  }
  return model;
}

// auto: coarse to fine from 1 megapixel (the largest view decides, so every shard agrees) and
// only with a geometric pass left after the working-size photometric one; explicit values stay.
TEST(PassInputs, AutoPhotometricScaleFollowsTheLargestWorkingImage) {
  const auto resolved = [](const Model& model, const std::string& scale, int geom_passes) {
    PatchMatchOptions options;
    options.photometric_scale = scale;
    options.num_geom_passes = geom_passes;
    return ResolvePhotometricScale(model, options).photometric_scale;
  };
  EXPECT_EQ(resolved(ModelOfSizes({{640, 480}, {640, 480}}), "auto", 2), "1");      // the temple
  EXPECT_EQ(resolved(ModelOfSizes({{1280, 1024}, {1280, 1024}}), "auto", 2), "2");  // the walnut
  EXPECT_EQ(resolved(ModelOfSizes({{1000, 1000}}), "auto", 2), "2");                // the bound
  EXPECT_EQ(resolved(ModelOfSizes({{1000, 999}}), "auto", 2), "1");
  EXPECT_EQ(resolved(ModelOfSizes({{640, 480}, {2000, 1500}, {640, 480}}), "auto", 2), "2");
  EXPECT_EQ(resolved(ModelOfSizes({{2000, 1500}}), "auto", 5), "2");
  // With one pass after pass 0 coarse to fine would leave no geometric pass; with none it is
  // not allowed.
  EXPECT_EQ(resolved(ModelOfSizes({{2000, 1500}}), "auto", 1), "1");
  EXPECT_EQ(resolved(ModelOfSizes({{2000, 1500}}), "auto", 0), "1");
  for (const char* explicit_scale : {"1", "2", "4"}) {
    EXPECT_EQ(resolved(ModelOfSizes({{640, 480}}), explicit_scale, 2), explicit_scale);
    EXPECT_EQ(resolved(ModelOfSizes({{2000, 1500}}), explicit_scale, 2), explicit_scale);
  }
  // An unresolved auto has no number, so nothing can run a schedule it did not resolve.
  EXPECT_THROW(PatchMatchOptions().NumPhotometricPasses(), Error);
  // Whether geometric maps come out is known before the workspace is read.
  for (int geom_passes : {0, 1, 2, 3}) {
    PatchMatchOptions options;
    options.num_geom_passes = geom_passes;
    EXPECT_EQ(options.LastPassIsGeometric(), geom_passes >= 1) << geom_passes;
    for (const char* scale : {"1", "2"}) {
      options.photometric_scale = scale;
      if (geom_passes > 0 || std::string(scale) == "1") {
        EXPECT_EQ(options.LastPassIsGeometric(), options.IsGeometricPass(geom_passes)) << scale;
      }
    }
  }
}

}  // namespace
}  // namespace sdmvs
