// export-depth: png16 / PFM / npy round trips through readers we did not write (OpenCV's
// imread for PNG and PFM; the .npy header parsed by its published layout), previews, and the
// workspace-level export.
#include "sdmvs/io/depth_export.h"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/io/dense_map_io.h"
#include "test_support.h"

namespace sdmvs {
namespace {

DenseMap RampDepth(int width, int height) {
  DenseMap depth(width, height, 1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) depth.At(x, y) = (x + y) % 7 == 0 ? 0.0f : 1.0f + 0.01f * x + 0.1f * y;
  }
  return depth;
}

DenseMap TiltedNormals(int width, int height) {
  DenseMap normal(width, height, 3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      Eigen::Vector3f n(0.3f * (x - width / 2.0f) / width, -0.5f * y / height, -1.0f);
      n.normalize();
      for (int c = 0; c < 3; ++c) normal.At(x, y, c) = n[c];
    }
  }
  return normal;
}

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(DepthExport, Png16RoundTripThroughOpenCv) {
  const std::string dir = test::TempDir();
  const DenseMap depth = RampDepth(40, 30);
  EXPECT_EQ(WriteDepthPng16(dir + "/d.png", depth, 1000.0), 0);
  const cv::Mat image = cv::imread(dir + "/d.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(image.type(), CV_16UC1);
  ASSERT_EQ(image.cols, 40);
  ASSERT_EQ(image.rows, 30);
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 40; ++x) {
      const uint16_t expected = static_cast<uint16_t>(std::lround(depth.At(x, y) * 1000.0));
      ASSERT_EQ(image.at<uint16_t>(y, x), expected) << x << "," << y;
    }
  }
  // Depths beyond 65535 / scale are written as 0 and counted.
  EXPECT_EQ(WriteDepthPng16(dir + "/clip.png", DenseMap(4, 4, 1, 70.0f), 1000.0), 16);
  EXPECT_EQ(AutoPng16Scale(4.2), 10000.0);
  EXPECT_EQ(AutoPng16Scale(0.21), 100000.0);
  EXPECT_EQ(AutoPng16Scale(138.6), 100.0);
}

TEST(DepthExport, PfmRoundTripThroughOpenCv) {
  const std::string dir = test::TempDir();
  const DenseMap depth = RampDepth(40, 30);
  WritePfm(dir + "/d.pfm", depth);
  const cv::Mat image = cv::imread(dir + "/d.pfm", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(image.type(), CV_32FC1);
  ASSERT_EQ(image.rows, 30);
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 40; ++x) ASSERT_EQ(image.at<float>(y, x), depth.At(x, y)) << x << "," << y;
  }
  const DenseMap normal = TiltedNormals(20, 10);
  WritePfm(dir + "/n.pfm", normal);
  const cv::Mat colour = cv::imread(dir + "/n.pfm", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(colour.type(), CV_32FC3);
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 20; ++x) {
      const cv::Vec3f bgr = colour.at<cv::Vec3f>(y, x);  // OpenCV returns BGR
      ASSERT_EQ(bgr[2], normal.At(x, y, 0));
      ASSERT_EQ(bgr[1], normal.At(x, y, 1));
      ASSERT_EQ(bgr[0], normal.At(x, y, 2));
    }
  }
  EXPECT_THROW(WritePfm(dir + "/bad.pfm", DenseMap(4, 4, 2)), Error);
}

TEST(DepthExport, NpyHeaderAndData) {
  const std::string dir = test::TempDir();
  const DenseMap normal = TiltedNormals(20, 10);
  WriteNpy(dir + "/n.npy", normal);
  const std::string bytes = FileBytes(dir + "/n.npy");
  ASSERT_GE(bytes.size(), 10u);
  EXPECT_EQ(bytes.substr(0, 6), std::string("\x93NUMPY", 6));
  EXPECT_EQ(bytes[6], 1);
  EXPECT_EQ(bytes[7], 0);
  const size_t header_len = static_cast<uint8_t>(bytes[8]) | (static_cast<uint8_t>(bytes[9]) << 8);
  EXPECT_EQ((10 + header_len) % 64, 0u);
  const std::string header = bytes.substr(10, header_len);
  EXPECT_EQ(header.back(), '\n');
  EXPECT_NE(header.find("'descr': '<f4'"), std::string::npos);
  EXPECT_NE(header.find("'fortran_order': False"), std::string::npos);
  EXPECT_NE(header.find("'shape': (10, 20, 3)"), std::string::npos);
  ASSERT_EQ(bytes.size(), 10 + header_len + 20 * 10 * 3 * 4);
  // C order, channels last: element (y, x, c) at ((y * W) + x) * C + c.
  const char* data = bytes.data() + 10 + header_len;
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 20; ++x) {
      for (int c = 0; c < 3; ++c) {
        float v;
        std::memcpy(&v, data + 4 * ((y * 20 + x) * 3 + c), 4);
        ASSERT_EQ(v, normal.At(x, y, c));
      }
    }
  }
  WriteNpy(dir + "/d.npy", RampDepth(40, 30));
  EXPECT_NE(FileBytes(dir + "/d.npy").find("'shape': (30, 40)"), std::string::npos);
}

TEST(DepthExport, PreviewsAreColourImagesWithBlackInvalidPixels) {
  const std::string dir = test::TempDir();
  const DenseMap depth = RampDepth(40, 30);
  DenseMap normal = TiltedNormals(40, 30);
  for (int c = 0; c < 3; ++c) normal.At(5, 5, c) = 0;
  DenseMap cost(40, 30, 1, 0.3f);
  cost.At(1, 1) = NAN;
  WriteViewPreviews(dir + "/stereo", "sub/view.png", depth, normal, cost);
  for (const char* map : {"depth", "normal", "cost"}) {
    const std::string path = dir + "/stereo/previews/sub/view.png." + map + ".png";
    const cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(image.empty()) << path;
    EXPECT_EQ(image.type(), CV_8UC3);
    EXPECT_EQ(image.cols, 40);
  }
  const cv::Mat d = cv::imread(dir + "/stereo/previews/sub/view.png.depth.png", cv::IMREAD_UNCHANGED);
  EXPECT_EQ(d.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));  // depth 0 there
  EXPECT_NE(d.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 0, 0));
  const cv::Mat n = cv::imread(dir + "/stereo/previews/sub/view.png.normal.png", cv::IMREAD_UNCHANGED);
  EXPECT_EQ(n.at<cv::Vec3b>(5, 5), cv::Vec3b(0, 0, 0));
  // RGB = (n * 0.5 + 0.5) * 255, stored BGR.
  const cv::Vec3b p = n.at<cv::Vec3b>(7, 9);
  EXPECT_NEAR(p[2], (normal.At(9, 7, 0) * 0.5 + 0.5) * 255, 0.6);
  EXPECT_NEAR(p[1], (normal.At(9, 7, 1) * 0.5 + 0.5) * 255, 0.6);
  EXPECT_NEAR(p[0], (normal.At(9, 7, 2) * 0.5 + 0.5) * 255, 0.6);
  const cv::Mat c = cv::imread(dir + "/stereo/previews/sub/view.png.cost.png", cv::IMREAD_UNCHANGED);
  EXPECT_EQ(c.at<cv::Vec3b>(1, 1), cv::Vec3b(0, 0, 0));
  PreviewOptions bad;
  bad.colormap = "rainbow";
  EXPECT_THROW(WriteDepthPreview(dir + "/x.png", depth, bad), Error);
}

TEST(DepthExport, RunExportDepthOverAWorkspace) {
  const std::string ws = test::TempDir();
  const DenseMap depth = RampDepth(40, 30);
  WriteDenseMap(ws + "/stereo/depth_maps/a.png.geometric.bin", depth);
  WriteDenseMap(ws + "/stereo/depth_maps/b.png.geometric.bin", depth);
  WriteDenseMap(ws + "/stereo/normal_maps/a.png.geometric.bin", TiltedNormals(40, 30));
  ExportDepthOptions options;
  options.formats = {"png16", "pfm", "npy", "preview"};
  options.maps = {"depth", "normal"};
  const ExportDepthReport report = RunExportDepth(ws, options);
  EXPECT_EQ(report.views, 2);
  // depth: 4 files per view; normal (a only): pfm, npy, preview.
  EXPECT_EQ(report.files, 2 * 4 + 3);
  // Max depth 1.39 + 2.9 = 4.29 -> scale 10000.
  EXPECT_EQ(report.png16_scale, 10000.0);
  const std::string out = ws + "/stereo/export";
  for (const char* f : {"a.png.depth.png", "a.png.depth.pfm", "a.png.depth.npy", "a.png.depth.preview.png",
                        "a.png.normal.pfm", "a.png.normal.npy", "a.png.normal.preview.png",
                        "b.png.depth.png", "png16_scale.txt"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(out + "/" + f)) << f;
  }
  EXPECT_FALSE(std::filesystem::exists(out + "/b.png.normal.pfm"));
  EXPECT_NE(FileBytes(out + "/png16_scale.txt").find("scale 10000"), std::string::npos);
  options.kind = "photometric";
  EXPECT_THROW(RunExportDepth(ws, options), Error);
  options.kind = "geometric";
  options.formats = {"exr"};
  EXPECT_THROW(RunExportDepth(ws, options), Error);
}

}  // namespace
}  // namespace sdmvs
