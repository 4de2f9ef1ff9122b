// The written synthetic workspace: COLMAP model, images, masks and GT read back with the
// project's readers (and OpenCV) unchanged; the sdmvs-synth CLI writes it and fails cleanly.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/io/colmap_model.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

SynthOptions TinyOptions() {
  SynthOptions o;
  o.width = 96;
  o.height = 72;
  o.num_views = 5;
  o.gt_surface_points = 2000;
  o.num_sparse_points = 100;
  return o;
}

std::string FileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(SynthWriter, WorkspaceReadsBackUnchanged) {
  const SynthScene scene = RenderSyntheticScene(TinyOptions());
  const std::string dir = test::TempDir();
  WriteSyntheticScene(scene, dir);

  const Model model = ReadColmapModel(dir + "/sparse", dir + "/images");
  ASSERT_EQ(model.views.size(), scene.views.size());
  for (size_t i = 0; i < model.views.size(); ++i) {
    const Camera& a = scene.views[i].camera;
    const Camera& b = model.views[i].camera;
    EXPECT_EQ(model.views[i].name, scene.views[i].name);
    EXPECT_EQ(b.width, a.width);
    EXPECT_EQ(b.height, a.height);
    EXPECT_LT((b.K - a.K).cwiseAbs().maxCoeff(), 1e-9 * a.K(0, 0));
    EXPECT_LT((b.R - a.R).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((b.t - a.t).cwiseAbs().maxCoeff(), 1e-9);
  }
  ASSERT_EQ(model.points.size(), scene.model.points.size());
  for (size_t i = 0; i < model.points.size(); ++i) {
    EXPECT_LT((model.points[i].xyz - scene.model.points[i].xyz).norm(), 1e-9);
    std::vector<int> views = model.points[i].views;
    std::sort(views.begin(), views.end());
    EXPECT_EQ(views, scene.model.points[i].views);
  }

  for (const SynthView& v : scene.views) {
    const cv::Mat bgr = cv::imread(dir + "/images/" + v.name, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(bgr.type(), CV_8UC3) << v.name;
    ASSERT_EQ(bgr.cols, v.camera.width);
    ASSERT_EQ(bgr.rows, v.camera.height);
    const cv::Mat labels = cv::imread(dir + "/masks/" + v.name + ".png", cv::IMREAD_UNCHANGED);
    ASSERT_EQ(labels.type(), CV_16UC1) << v.name;
    for (int y = 0; y < bgr.rows; ++y) {
      for (int x = 0; x < bgr.cols; ++x) {
        const size_t k = static_cast<size_t>(y) * bgr.cols + x;
        const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
        ASSERT_EQ(p[2], v.rgb[3 * k + 0]);
        ASSERT_EQ(p[1], v.rgb[3 * k + 1]);
        ASSERT_EQ(p[0], v.rgb[3 * k + 2]);
        ASSERT_EQ(labels.at<uint16_t>(y, x), v.labels[k]);
      }
    }
    const DenseMap depth = ReadDenseMap(dir + "/gt/" + v.name + ".depth.bin");
    EXPECT_EQ(depth.channels, 1);
    EXPECT_EQ(depth.data, v.depth.data);
    const DenseMap normal = ReadDenseMap(dir + "/gt/" + v.name + ".normal.bin");
    EXPECT_EQ(normal.channels, 3);
    EXPECT_EQ(normal.data, v.normal.data);
  }
  const PointCloud cloud = ReadPly(dir + "/gt/surface.ply");
  ASSERT_EQ(cloud.points.size(), scene.surface_points.size());
  EXPECT_EQ(cloud.points.front(), scene.surface_points.front());
  EXPECT_EQ(cloud.normals.back(), scene.surface_normals.back());
  EXPECT_EQ(cloud.colors.size(), cloud.points.size());
  EXPECT_TRUE(fs::exists(dir + "/gt/labels.txt"));

  // No temporary file is left behind.
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

TEST(SynthWriter, SameSeedGivesByteIdenticalFilesAndGtViewsSelectMaps) {
  const std::string dir = test::TempDir();
  SynthWriteOptions only_some;
  only_some.gt_views = "1,3";
  only_some.gt_normals = false;
  WriteSyntheticScene(RenderSyntheticScene(TinyOptions()), dir + "/a");
  WriteSyntheticScene(RenderSyntheticScene(TinyOptions()), dir + "/b", only_some);
  for (const char* name : {"view_00.png", "view_04.png"}) {
    const std::string a = FileBytes(fs::path(dir) / "a" / "images" / name);
    ASSERT_FALSE(a.empty());
    EXPECT_EQ(a, FileBytes(fs::path(dir) / "b" / "images" / name)) << name;
  }
  EXPECT_EQ(FileBytes(fs::path(dir) / "a/sparse/points3D.txt"),
            FileBytes(fs::path(dir) / "b/sparse/points3D.txt"));
  EXPECT_FALSE(fs::exists(dir + "/b/gt/view_00.png.depth.bin"));
  EXPECT_TRUE(fs::exists(dir + "/b/gt/view_01.png.depth.bin"));
  EXPECT_TRUE(fs::exists(dir + "/b/gt/view_03.png.depth.bin"));
  EXPECT_FALSE(fs::exists(dir + "/b/gt/view_01.png.normal.bin"));
}

TEST(SynthWriter, UnwritableFolderIsOneLineError) {
  const SynthScene scene = RenderSyntheticScene(TinyOptions());
  const std::string dir = test::TempDir();
  std::ofstream(dir + "/file") << "x";
  try {
    WriteSyntheticScene(scene, dir + "/file/scene");
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(dir + "/file"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

TEST(SynthCli, WritesAWorkspaceAndRejectsBadOptionsWithOneLine) {
  const std::string binary = test::BinaryPath("sdmvs-synth");
  SDMVS_SKIP_IF_MISSING(!fs::exists(binary), "sdmvs-synth not built: " << binary);
  const std::string dir = test::TempDir();
  std::string output;
  ASSERT_EQ(test::RunCommand(binary + " " + dir + "/scene --num_views 5 --width 64 --height 48"
                                          " --gt_surface_points 500 --num_sparse_points 40"
                                          " --scene textureless --seed 7",
                             &output),
            0)
      << output;
  EXPECT_NE(output.find(dir + "/scene"), std::string::npos) << output;
  EXPECT_TRUE(fs::exists(dir + "/scene/images/view_04.png"));
  EXPECT_TRUE(fs::exists(dir + "/scene/masks/view_04.png.png"));
  EXPECT_TRUE(fs::exists(dir + "/scene/gt/view_04.png.depth.bin"));
  EXPECT_TRUE(fs::exists(dir + "/scene/sparse/points3D.txt"));

  for (const char* bad : {"--num_views 1", "--scene marble", "--width -3", "--gt_views 9",
                          "--supersample x", "--no_such_option 3"}) {
    output.clear();
    EXPECT_NE(test::RunCommand(binary + " " + dir + "/bad " + bad, &output), 0) << bad;
    ASSERT_FALSE(output.empty()) << bad;
    EXPECT_EQ(output.find('\n'), output.size() - 1) << bad << ": " << output;
  }
  EXPECT_FALSE(fs::exists(dir + "/bad/images"));
}

}  // namespace
}  // namespace sdmvs
