// Instance masks: loading label / colour PNGs, the errors for wrong sizes and bad files,
// per-view lookup (sub-folders, both file-name conventions, sam / auto / none), nearest
// resampling and pyramid levels, option checks. Expected values are literal or recomputed
// from the documented formula in double precision.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <random>
#include <set>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/depth/full_method.h"
#include "sdmvs/seg/instance_masks.h"
#include "test_support.h"

namespace sdmvs {
namespace {
namespace fs = std::filesystem;

using test::ErrorOf;

std::set<uint16_t> LabelSet(const LabelMap& map) {
  return std::set<uint16_t>(map.labels.begin(), map.labels.end());
}

// A map of bw x bh blocks of block x block pixels with distinct labels (some 0).
cv::Mat BlockMask(int bw, int bh, int block, int depth) {
  cv::Mat mask(bh * block, bw * block, depth);
  for (int y = 0; y < mask.rows; ++y) {
    for (int x = 0; x < mask.cols; ++x) {
      const int id = (y / block) * bw + (x / block);  // 0 for the top-left block
      const int value = depth == CV_16U ? id * 4099 % 65536 : id * 37 % 256;
      if (depth == CV_16U) {
        mask.at<uint16_t>(y, x) = static_cast<uint16_t>(value);
      } else {
        mask.at<uint8_t>(y, x) = static_cast<uint8_t>(value);
      }
    }
  }
  return mask;
}

Image FlatImage(int width, int height, float value = 128) {
  Image image;
  image.width = width;
  image.height = height;
  image.gray.assign(static_cast<size_t>(width) * height, value);
  image.rgb.assign(static_cast<size_t>(width) * height * 3, static_cast<uint8_t>(value));
  return image;
}

View NamedView(const std::string& name) {
  View view;
  view.name = name;
  return view;
}

TEST(LoadInstanceMask, EightBitLabelsAreTakenAsIs) {
  const std::string path = test::TempDir() + "/mask8.png";
  const cv::Mat mask = BlockMask(4, 3, 5, CV_8U);
  ASSERT_TRUE(cv::imwrite(path, mask));
  const LabelMap map = LoadInstanceMask(path, 20, 15);
  ASSERT_EQ(map.width, 20);
  ASSERT_EQ(map.height, 15);
  for (int y = 0; y < 15; ++y) {
    for (int x = 0; x < 20; ++x) ASSERT_EQ(map.at(x, y), mask.at<uint8_t>(y, x)) << x << "," << y;
  }
  EXPECT_EQ(map.at(0, 0), 0);      // block 0 stays unlabelled
  EXPECT_EQ(CountLabels(map), 12);
}

TEST(LoadInstanceMask, SixteenBitLabelsKeepTheFullRange) {
  const std::string path = test::TempDir() + "/mask16.png";
  cv::Mat mask = BlockMask(5, 4, 3, CV_16U);
  mask.at<uint16_t>(11, 14) = 65535;
  ASSERT_TRUE(cv::imwrite(path, mask));
  const LabelMap map = LoadInstanceMask(path, 0, 0);  // 0 x 0: any size
  ASSERT_EQ(map.width, 15);
  ASSERT_EQ(map.height, 12);
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 15; ++x) ASSERT_EQ(map.at(x, y), mask.at<uint16_t>(y, x));
  }
  EXPECT_EQ(map.at(14, 11), 65535);
  EXPECT_EQ(map.at(4, 1), 1 * 4099);
}

TEST(LoadInstanceMask, ColourMasksBecomeLabelsOneToN) {
  // Black stays 0; the other colours are numbered by packed 0xRRGGBB: blue (0x0000ff) = 1,
  // green (0x00ff00) = 2, red (0xff0000) = 3.
  const std::string path = test::TempDir() + "/rgb.png";
  cv::Mat rgb(2, 4, CV_8UC3);
  const cv::Vec3b black(0, 0, 0), red(0, 0, 255), green(0, 255, 0), blue(255, 0, 0);  // B, G, R
  const cv::Vec3b colours[2][4] = {{red, red, green, black}, {blue, green, green, red}};
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) rgb.at<cv::Vec3b>(y, x) = colours[y][x];
  }
  ASSERT_TRUE(cv::imwrite(path, rgb));
  const LabelMap map = LoadInstanceMask(path, 4, 2);
  EXPECT_EQ(map.labels, (std::vector<uint16_t>{3, 3, 2, 0, 1, 2, 2, 3}));

  // RGBA: alpha is ignored.
  const std::string rgba_path = test::TempDir() + "/rgba.png";
  cv::Mat rgba;
  cv::cvtColor(rgb, rgba, cv::COLOR_BGR2BGRA);
  rgba.at<cv::Vec4b>(0, 0)[3] = 10;
  ASSERT_TRUE(cv::imwrite(rgba_path, rgba));
  EXPECT_EQ(LoadInstanceMask(rgba_path, 4, 2).labels, map.labels);
}

TEST(LoadInstanceMask, WrongSizeNamesMaskAndImage) {
  const std::string path = test::TempDir() + "/x.png";
  ASSERT_TRUE(cv::imwrite(path, cv::Mat(240, 320, CV_8U, cv::Scalar(1))));
  EXPECT_EQ(ErrorOf([&] { LoadInstanceMask(path, 640, 480, "x.png"); }),
            "mask '" + path + "' is 320x240 but image 'x.png' is 640x480");
  EXPECT_EQ(ErrorOf([&] { LoadInstanceMask(path, 640, 480); }),
            "mask '" + path + "' is 320x240 but its image is 640x480");
}

TEST(LoadInstanceMask, UnreadableFilesAreErrorsNamingTheFile) {
  const std::string dir = test::TempDir();
  const std::string missing = dir + "/missing.png";
  std::string message = ErrorOf([&] { LoadInstanceMask(missing, 0, 0); });
  EXPECT_NE(message.find(missing), std::string::npos) << message;

  const std::string garbage = dir + "/garbage.png";
  std::ofstream(garbage) << "this is not a PNG file";
  message = ErrorOf([&] { LoadInstanceMask(garbage, 0, 0); });
  EXPECT_NE(message.find(garbage), std::string::npos) << message;

  const std::string folder = dir + "/folder.png";
  fs::create_directories(folder);
  message = ErrorOf([&] { LoadInstanceMask(folder, 0, 0); });
  EXPECT_NE(message.find(folder), std::string::npos) << message;

  const std::string floats = dir + "/float.tiff";
  ASSERT_TRUE(cv::imwrite(floats, cv::Mat(4, 4, CV_32F, cv::Scalar(1.5))));
  message = ErrorOf([&] { LoadInstanceMask(floats, 0, 0); });
  EXPECT_NE(message.find(floats), std::string::npos) << message;
  EXPECT_NE(message.find("8- or 16-bit"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(ResampleLabels, FollowsThePixelCentreFormula) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> value(0, 65535);
  LabelMap map;
  map.width = 37;
  map.height = 23;
  for (int i = 0; i < map.width * map.height; ++i) map.labels.push_back(static_cast<uint16_t>(value(rng)));
  for (const auto& [w, h] : {std::pair<int, int>{18, 11}, {9, 5}, {1, 1}, {37, 23}, {80, 51}, {100, 7}}) {
    const LabelMap out = ResampleLabels(map, w, h);
    ASSERT_EQ(out.width, w);
    ASSERT_EQ(out.height, h);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const int sx = static_cast<int>(std::floor((x + 0.5) * map.width / w));
        const int sy = static_cast<int>(std::floor((y + 0.5) * map.height / h));
        ASSERT_EQ(out.at(x, y), map.at(sx, sy)) << w << "x" << h << " at " << x << "," << y;
      }
    }
  }
  EXPECT_EQ(ResampleLabels(map, 37, 23).labels, map.labels);
  EXPECT_THROW(ResampleLabels(map, 0, 5), Error);
  EXPECT_THROW(DownsampleLabels(map, 38, 23), Error);
}

TEST(ResampleLabels, NearestKeepsTheLabelSetAndTheValues) {
  // Blocks of 8 pixels survive down to 1/4 and up to any size; no value is invented.
  const cv::Mat block = BlockMask(6, 4, 8, CV_16U);
  LabelMap map;
  map.width = block.cols;
  map.height = block.rows;
  map.labels.assign(block.begin<uint16_t>(), block.end<uint16_t>());
  const std::set<uint16_t> labels = LabelSet(map);
  ASSERT_EQ(labels.size(), 24u);
  for (const auto& [w, h] : {std::pair<int, int>{12, 8}, {24, 16}, {13, 9}, {96, 64}, {150, 101}}) {
    EXPECT_EQ(LabelSet(ResampleLabels(map, w, h)), labels) << w << "x" << h;
  }
}

TEST(LabelPyramid, LevelSizesAreFlooredHalves) {
  LabelMap map;
  map.width = 37;
  map.height = 23;
  map.labels.assign(37 * 23, 4);
  map.labels[0] = 9;
  const std::vector<LabelMap> levels = LabelPyramid(map, 3);
  ASSERT_EQ(levels.size(), 3u);
  EXPECT_EQ(levels[0].labels, map.labels);
  EXPECT_EQ(levels[1].width, 18);
  EXPECT_EQ(levels[1].height, 11);
  EXPECT_EQ(levels[2].width, 9);
  EXPECT_EQ(levels[2].height, 5);
  EXPECT_EQ(levels[1].labels, DownsampleLabels(map, 18, 11).labels);
  EXPECT_EQ(LabelPyramid(map, 7).back().width, 1);  // 37 >> 6 = 0, kept at one pixel
}

class InstanceMaskForViewTest : public ::testing::Test {
 protected:
  void SetUp() override { root_ = test::TempDir(); }
  std::string WriteMask(const std::string& relative, const cv::Mat& mask) {
    const fs::path path = fs::path(root_) / "masks" / relative;
    fs::create_directories(path.parent_path());
    EXPECT_TRUE(cv::imwrite(path.string(), mask));
    return path.string();
  }
  std::string root_;
};

TEST_F(InstanceMaskForViewTest, SubfolderMaskIsResampledToTheWorkingResolution) {
  const cv::Mat mask = BlockMask(4, 3, 16, CV_16U);  // 64 x 48, full resolution
  WriteMask("dslr/img_01.png.png", mask);
  SegmentationOptions options;
  options.method = "sam";
  const LabelMap map = InstanceMaskForView(root_, NamedView("dslr/img_01.png"), FlatImage(32, 24), options);
  ASSERT_EQ(map.width, 32);
  ASSERT_EQ(map.height, 24);
  for (int y = 0; y < 24; ++y) {
    for (int x = 0; x < 32; ++x) ASSERT_EQ(map.at(x, y), mask.at<uint16_t>(2 * y + 1, 2 * x + 1));
  }
  EXPECT_EQ(CountLabels(map), 12);
}

TEST_F(InstanceMaskForViewTest, StemNamedMaskIsFoundToo) {
  WriteMask("cam/a.png", BlockMask(2, 2, 4, CV_8U));  // for image cam/a.jpg
  SegmentationOptions options;
  options.method = "auto";
  EXPECT_EQ(FindInstanceMask(root_, "cam/a.jpg"), (fs::path(root_) / "masks/cam/a.png").string());
  const LabelMap map = InstanceMaskForView(root_, NamedView("cam/a.jpg"), FlatImage(8, 8), options);
  EXPECT_EQ(CountLabels(map), 4);
  EXPECT_EQ(map.at(7, 7), 3 * 37);
}

TEST_F(InstanceMaskForViewTest, OtherAspectRatioIsAnError) {
  const std::string path = WriteMask("x.png.png", cv::Mat(200, 320, CV_8U, cv::Scalar(1)));
  SegmentationOptions options;
  options.method = "sam";
  const std::string message =
      ErrorOf([&] { InstanceMaskForView(root_, NamedView("x.png"), FlatImage(64, 48), options); });
  EXPECT_EQ(message.rfind("mask '" + path + "' is 320x200 but image 'x.png' is 64x48", 0), 0u) << message;
  // Off by one pixel of rounding (e.g. a 641x481 image shown at 320x240) is accepted.
  WriteMask("y.png.png", cv::Mat(481, 641, CV_8U, cv::Scalar(2)));
  EXPECT_EQ(CountLabels(InstanceMaskForView(root_, NamedView("y.png"), FlatImage(320, 240), options)), 1);
}

TEST_F(InstanceMaskForViewTest, SamWithoutMaskNamesTheExpectedPath) {
  SegmentationOptions options;
  options.method = "sam";
  const std::string message =
      ErrorOf([&] { InstanceMaskForView(root_, NamedView("sub/v.jpg"), FlatImage(8, 8), options); });
  EXPECT_NE(message.find((fs::path(root_) / "masks/sub/v.jpg.png").string()), std::string::npos) << message;
  EXPECT_NE(message.find((fs::path(root_) / "masks/sub/v.png").string()), std::string::npos) << message;
}

TEST_F(InstanceMaskForViewTest, AutoFallsBackToGraphAndNoneIsOneLabel) {
  // Dark | bright, split along a slanted edge (see segmentation_test.cpp for why slanted).
  Image image = FlatImage(40, 30, 30);
  for (int y = 0; y < 30; ++y) {
    for (int x = 15 + y / 3; x < 40; ++x) {
      const size_t i = static_cast<size_t>(y) * 40 + x;
      image.gray[i] = 220;
      image.rgb[3 * i] = image.rgb[3 * i + 1] = image.rgb[3 * i + 2] = 220;
    }
  }
  SegmentationOptions options;  // auto
  const LabelMap graph = InstanceMaskForView(root_, NamedView("v.png"), image, options);
  EXPECT_EQ(CountLabels(graph), 2);
  EXPECT_NE(graph.at(0, 0), graph.at(39, 29));
  options.method = "none";
  const LabelMap none = InstanceMaskForView(root_, NamedView("v.png"), image, options);
  EXPECT_EQ(LabelSet(none), std::set<uint16_t>{1});
  EXPECT_EQ(none.width, 40);
}

TEST_F(InstanceMaskForViewTest, AutoResolvesToSamOnlyWhenEveryViewHasAMask) {
  std::vector<View> views = {NamedView("a.png"), NamedView("b.png")};
  SegmentationOptions options;
  WriteMask("a.png.png", cv::Mat(4, 4, CV_8U, cv::Scalar(1)));
  EXPECT_EQ(ResolveSegmentationMethod(root_, views, options), "graph");
  WriteMask("b.png", cv::Mat(4, 4, CV_8U, cv::Scalar(1)));
  EXPECT_EQ(ResolveSegmentationMethod(root_, views, options), "sam");
  options.method = "slic";
  EXPECT_EQ(ResolveSegmentationMethod(root_, views, options), "slic");
}

TEST(SegmentationOptions, CheckNamesTheOption) {
  SegmentationOptions options;
  EXPECT_NO_THROW(options.Check());
  options.method = "sam2";
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("--segmentation 'sam2'"), std::string::npos);
  options = SegmentationOptions();
  options.graph_k = -1;
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("--Segmentation.graph_k"), std::string::npos);
  options = SegmentationOptions();
  options.graph_sigma = 0;
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("--Segmentation.graph_sigma"), std::string::npos);
  options = SegmentationOptions();
  options.graph_min_size = 1.5;
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("--Segmentation.graph_min_size"), std::string::npos);
  options = SegmentationOptions();
  options.slic_region_size = 1;
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("--Segmentation.slic_region_size"), std::string::npos);
  options = SegmentationOptions();
  options.slic_iterations = 0;
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("--Segmentation.slic_iterations"), std::string::npos);
  options = SegmentationOptions();
  options.slic_ruler = std::nan("");
  EXPECT_NE(ErrorOf([&] { options.Check(); }).find("--Segmentation.slic_ruler"), std::string::npos);
}

// --PatchMatch.deformed_offset auto follows where the masks come from: the paper's offset for
// mask files (their boundaries are taken as depth edges), the minimal shift otherwise.
TEST(InstanceMasks, DeformedOffsetAutoFollowsTheMaskSource) {
  const std::string dir = test::TempDir();
  const std::string root = test::WriteTinySyntheticScene(dir, "offset_auto", 3, 48, 36);
  WorkspaceOptions workspace_options;
  workspace_options.output_path = dir + "/offset_auto_out";
  const Workspace ws = LoadWorkspace(root, workspace_options);
  PatchMatchOptions options = FullSdMvsOptions();
  options.deformed_offset = "auto";
  SegmentationOptions segmentation;  // auto: every view has masks/<name>.png
  EXPECT_EQ(ResolveDeformedOffset(ws, options, segmentation).deformed_offset, "paper");
  segmentation.method = "sam";
  EXPECT_EQ(ResolveDeformedOffset(ws, options, segmentation).deformed_offset, "paper");
  for (const char* method : {"graph", "slic", "none"}) {
    segmentation.method = method;
    EXPECT_EQ(ResolveDeformedOffset(ws, options, segmentation).deformed_offset, "minimal") << method;
  }
  // An explicit choice is kept.
  options.deformed_offset = "paper";
  EXPECT_EQ(ResolveDeformedOffset(ws, options, segmentation).deformed_offset, "paper");
  // One mask missing: auto segments every view, so the minimal shift.
  options.deformed_offset = "auto";
  segmentation.method = "auto";
  fs::remove(fs::path(root) / "masks" / (ws.model.views[1].name + ".png"));
  EXPECT_EQ(ResolveDeformedOffset(ws, options, segmentation).deformed_offset, "minimal");
}

}  // namespace
}  // namespace sdmvs
