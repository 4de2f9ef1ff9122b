// Workspaces: format detection, image checks, max_image_size, view selection and depth ranges
// on the shared scenes, path helpers.
#include "sdmvs/io/workspace.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/io/colmap_model.h"
#include "sdmvs/io/middlebury.h"
#include "sdmvs/io/view_selection.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

std::string Scene(const std::string& name) {
  const std::string data = test::SharedDataDir();
  if (data.empty() || !fs::is_directory(data + "/" + name)) return "";
  return data + "/" + name;
}

// Every problem has distinct valid sources, none equal to its reference, and a sane range.
void ExpectSaneProblems(const Workspace& ws, size_t min_sources) {
  ASSERT_EQ(ws.problems.size(), ws.model.views.size());
  for (size_t i = 0; i < ws.problems.size(); ++i) {
    const Problem& p = ws.problems[i];
    EXPECT_EQ(p.ref, static_cast<int>(i));
    EXPECT_GE(p.srcs.size(), min_sources) << ws.model.views[i].name;
    EXPECT_LE(p.srcs.size(), 10u);
    for (int s : p.srcs) {
      EXPECT_NE(s, p.ref);
      EXPECT_GE(s, 0);
      EXPECT_LT(s, static_cast<int>(ws.model.views.size()));
      EXPECT_EQ(std::count(p.srcs.begin(), p.srcs.end(), s), 1);
    }
    EXPECT_GT(p.depth_min, 0);
    EXPECT_GT(p.depth_max, p.depth_min);
  }
}

TEST(Workspace, TempleScene) {
  const std::string root = Scene("middlebury_templeSparseRing");
  SDMVS_SKIP_IF_MISSING(root.empty(), "no temple data");
  const Workspace ws = LoadWorkspace(root, WorkspaceOptions());
  EXPECT_EQ(ws.format, "colmap");
  ASSERT_EQ(ws.model.views.size(), 16u);
  ExpectSaneProblems(ws, 3);
  // View order follows COLMAP image ids, which are not in name order here (id 3 is 0004).
  const int v1 = ws.model.FindView("templeSR0001.png");
  const int v11 = ws.model.FindView("templeSR0011.png");
  ASSERT_EQ(v1, 0);
  EXPECT_EQ(ws.model.views[2].name, "templeSR0004.png");
  // README: the bounding box spans depths 0.516..0.624 in view 1.
  EXPECT_LE(ws.problems[v1].depth_min, 0.52);
  EXPECT_GE(ws.problems[v1].depth_max, 0.62);
  // Views 0001 and 0011 share one camera: a zero-baseline pair must not be a source.
  const auto& s0 = ws.problems[v1].srcs;
  EXPECT_EQ(std::count(s0.begin(), s0.end(), v11), 0);
  EXPECT_EQ(ws.FusedPath(), root + "/fused.ply");
  EXPECT_EQ(ws.DepthMapPath(2, "geometric"), root + "/stereo/depth_maps/templeSR0004.png.geometric.bin");
  EXPECT_EQ(ws.NormalMapPath(0, "photometric"), root + "/stereo/normal_maps/templeSR0001.png.photometric.bin");
  EXPECT_EQ(ws.CostMapPath(0, "photometric"), root + "/stereo/cost_maps/templeSR0001.png.photometric.bin");
  EXPECT_THROW(ws.DepthMapPath(16, "geometric"), Error);
}

TEST(Workspace, TempleParFileMatchesColmapModel) {
  const std::string root = Scene("middlebury_templeSparseRing");
  SDMVS_SKIP_IF_MISSING(root.empty(), "no temple data");
  const Model colmap = ReadColmapModel(root + "/sparse", root + "/images");
  const Model par = ReadMiddleburyModel(root + "/templeSR_par.txt", root + "/images");
  ASSERT_EQ(par.views.size(), 16u);
  for (const View& v : par.views) {
    const int i = colmap.FindView(v.name);
    ASSERT_GE(i, 0) << v.name;
    const Camera& a = v.camera;
    const Camera& b = colmap.views[i].camera;
    EXPECT_EQ(a.width, 640);
    EXPECT_EQ(a.height, 480);
    EXPECT_LE((a.K - b.K).cwiseAbs().maxCoeff(), 1e-9) << v.name;
    EXPECT_LE((a.R - b.R).cwiseAbs().maxCoeff(), 1e-9) << v.name;
    EXPECT_LE((a.t - b.t).cwiseAbs().maxCoeff(), 1e-9) << v.name;
  }
  // Forced as Middlebury (no sparse points): the depth range must come from the options.
  WorkspaceOptions options;
  options.input_format = "middlebury";
  try {
    LoadWorkspace(root, options);
    FAIL() << "no depth range, no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--depth_min"), std::string::npos) << e.what();
  }
  options.depth_min = 0.5;
  options.depth_max = 0.65;
  const Workspace ws = LoadWorkspace(root, options);
  EXPECT_EQ(ws.format, "middlebury");
  ExpectSaneProblems(ws, 2);  // nearest-centre fallback, no points
  EXPECT_EQ(ws.problems[3].depth_min, 0.5);
  EXPECT_EQ(ws.problems[3].depth_max, 0.65);
}

TEST(Workspace, WalnutEveryViewHasTwoSources) {
  const std::string root = Scene("robovision_walnut_2016_10_24__17_43_17");
  SDMVS_SKIP_IF_MISSING(root.empty(), "no walnut data");
  const Workspace ws = LoadWorkspace(root, WorkspaceOptions());
  ASSERT_EQ(ws.model.views.size(), 12u);
  ExpectSaneProblems(ws, 2);
  // README: observed depths 0.171..0.214 m over all views.
  for (const Problem& p : ws.problems) {
    EXPECT_LT(p.depth_min, 0.171 + 1e-3);
    EXPECT_GT(p.depth_max, 0.214 - 0.02);
    EXPECT_GT(p.depth_min, 0.1);
    EXPECT_LT(p.depth_max, 0.3);
  }
}

TEST(Workspace, DinoAndMiddleburyStereoScenes) {
  int loaded = 0;
  for (const auto& [name, views] : {std::pair<std::string, size_t>{"middlebury_dinoSparseRing", 16},
                                    {"middlebury2005_Art_halfsize", 7},
                                    {"middlebury2006_Aloe_halfsize", 7}}) {
    const std::string root = Scene(name);
    if (root.empty()) continue;
    const Workspace ws = LoadWorkspace(root, WorkspaceOptions());
    EXPECT_EQ(ws.model.views.size(), views) << name;
    ExpectSaneProblems(ws, views == 7 ? 6 : 3);
    ++loaded;
  }
  SDMVS_SKIP_IF_MISSING(loaded == 0, "no shared data");
}

TEST(Workspace, MaxImageSizeScalesCameras) {
  const std::string root = Scene("middlebury2005_Art_halfsize");
  SDMVS_SKIP_IF_MISSING(root.empty(), "no Art data");
  WorkspaceOptions options;
  options.max_image_size = 300;
  const Workspace ws = LoadWorkspace(root, options);
  const Camera& c = ws.model.views[0].camera;
  // 695x555 -> scale 300/695: 300 x round(239.57) = 240.
  EXPECT_EQ(c.width, 300);
  EXPECT_EQ(c.height, 240);
  EXPECT_NEAR(c.fx(), 695.0 * 300 / 695, 1e-9);
  EXPECT_NEAR(c.fy(), 695.0 * 240 / 555, 1e-9);
  EXPECT_NEAR(c.cx(), 347.5 * 300 / 695, 1e-9);
  // The model's name and image path are unchanged.
  EXPECT_EQ(ws.model.views[0].name, "view0.png");
  options.max_image_size = 1000;  // larger than the image: unchanged
  EXPECT_EQ(LoadWorkspace(root, options).model.views[0].camera.width, 695);
}

// Two 40x30 views with points in front, written as a COLMAP text model into `sparse`, with
// image names `prefix` + "a.png" / "b.png" under `images`.
void WriteTinyColmap(const std::string& sparse, const std::string& images, const std::string& prefix) {
  Model model;
  for (int i = 0; i < 2; ++i) {
    View v;
    v.name = prefix + (i ? "b.png" : "a.png");
    v.camera.width = 40;
    v.camera.height = 30;
    v.camera.K << 40, 0, 20, 0, 40, 15, 0, 0, 1;
    v.camera.t = Eigen::Vector3d(-0.3 * i, 0, 0);
    model.views.push_back(v);
    fs::create_directories(fs::path(images + "/" + v.name).parent_path());
    ASSERT_TRUE(cv::imwrite(images + "/" + v.name, cv::Mat(30, 40, CV_8UC1, cv::Scalar(5))));
  }
  for (int j = 0; j < 5; ++j) {
    SparsePoint p;
    p.xyz = Eigen::Vector3d(0.1 * j, 0, 2 + 0.1 * j);
    p.views = {0, 1};
    model.points.push_back(p);
  }
  WriteColmapModelText(model, sparse);
}

TEST(Workspace, FindsSparseZeroEth3dAndOverrides) {
  const std::string root = test::TempDir();
  WriteTinyColmap(root + "/a/sparse/0", root + "/a/images", "");
  Workspace ws = LoadWorkspace(root + "/a", WorkspaceOptions());
  EXPECT_EQ(ws.format, "colmap");
  EXPECT_EQ(ws.model.views[1].path, root + "/a/images/b.png");
  EXPECT_EQ(ws.problems[0].srcs, (std::vector<int>{1}));

  // ETH3D: dslr_calibration_undistorted/ with names relative to images/.
  WriteTinyColmap(root + "/eth/dslr_calibration_undistorted", root + "/eth/images",
                  "dslr_images_undistorted/");
  ws = LoadWorkspace(root + "/eth/", WorkspaceOptions());
  EXPECT_EQ(ws.model.views[0].name, "dslr_images_undistorted/a.png");
  EXPECT_EQ(ws.model.views[0].path, root + "/eth/images/dslr_images_undistorted/a.png");
  // Names with '/' give map paths in sub-folders.
  EXPECT_EQ(ws.DepthMapPath(0, "photometric"),
            root + "/eth/stereo/depth_maps/dslr_images_undistorted/a.png.photometric.bin");

  // --sparse_path and --image_path point elsewhere; --output_path moves the outputs.
  WriteTinyColmap(root + "/elsewhere/model", root + "/elsewhere/pictures", "");
  fs::create_directories(root + "/empty");
  WorkspaceOptions options;
  options.sparse_path = root + "/elsewhere/model";
  options.image_path = root + "/elsewhere/pictures";
  options.output_path = root + "/out";
  ws = LoadWorkspace(root + "/empty", options);
  EXPECT_EQ(ws.format, "colmap");
  EXPECT_EQ(ws.model.views[0].path, root + "/elsewhere/pictures/a.png");
  EXPECT_EQ(ws.FusedPath(), root + "/out/fused.ply");
  // Forced depth range overrides the points' range.
  options.depth_min = 0.25;
  ws = LoadWorkspace(root + "/empty", options);
  EXPECT_EQ(ws.problems[0].depth_min, 0.25);
  EXPECT_GT(ws.problems[0].depth_max, 2.4 * 1.25 - 0.1);
}

TEST(Workspace, OptionsCheckNamesTheOption) {
  auto expect_bad = [](WorkspaceOptions o, const std::string& name) {
    try {
      o.Check();
      FAIL() << name;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  WorkspaceOptions o;
  EXPECT_NO_THROW(o.Check());
  o.input_format = "colmapp";
  expect_bad(o, "--input_format");
  o = WorkspaceOptions();
  o.max_src_images = 0;
  expect_bad(o, "--max_src_images");
  o.max_src_images = 33;
  expect_bad(o, "--max_src_images");
  o = WorkspaceOptions();
  o.depth_min = -1;
  expect_bad(o, "--depth_min");
  o = WorkspaceOptions();
  o.depth_min = 2;
  o.depth_max = 1;
  expect_bad(o, "--depth_max");
  o = WorkspaceOptions();
  o.max_image_size = -5;
  expect_bad(o, "--max_image_size");
  o = WorkspaceOptions();
  o.min_triangulation_angle = std::nan("");
  expect_bad(o, "--min_triangulation_angle");
  testing::internal::CaptureStdout();
  WorkspaceOptions().Print();
  const std::string printed = testing::internal::GetCapturedStdout();
  EXPECT_NE(printed.find("  max_src_images = 10\n"), std::string::npos) << printed;
}

}  // namespace
}  // namespace sdmvs
