// Image loading for every channel layout and bit depth, header-only size reading, resizing.
#include "sdmvs/core/image.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "sdmvs/core/error.h"
#include "test_support.h"

namespace sdmvs {
namespace {

// A 3x2 colour pattern in OpenCV's B, G, R order; pixel (x, y) = (10x + 1, 50y + 2, 7x + 30y).
cv::Mat MakeBgr8() {
  cv::Mat m(2, 3, CV_8UC3);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) m.at<cv::Vec3b>(y, x) = cv::Vec3b(10 * x + 1, 50 * y + 2, 7 * x + 30 * y);
  }
  return m;
}

TEST(Image, LoadsRgbAndComputesGray) {
  const std::string path = test::TempDir() + "/rgb.png";
  const cv::Mat bgr = MakeBgr8();
  ASSERT_TRUE(cv::imwrite(path, bgr));
  const Image image = LoadImage(path);
  ASSERT_EQ(image.width, 3);
  ASSERT_EQ(image.height, 2);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      const size_t i = static_cast<size_t>(y) * 3 + x;
      EXPECT_EQ(image.rgb[3 * i + 0], p[2]);
      EXPECT_EQ(image.rgb[3 * i + 1], p[1]);
      EXPECT_EQ(image.rgb[3 * i + 2], p[0]);
      EXPECT_NEAR(image.gray[i], 0.299 * p[2] + 0.587 * p[1] + 0.114 * p[0], 1e-4);
    }
  }
}

TEST(Image, DropsAlphaAndScales16Bit) {
  const std::string dir = test::TempDir();
  cv::Mat bgra;
  cv::Mat channels[4];
  cv::split(MakeBgr8(), channels);
  channels[3] = cv::Mat(2, 3, CV_8UC1, cv::Scalar(17));
  cv::merge(channels, 4, bgra);
  ASSERT_TRUE(cv::imwrite(dir + "/rgba.png", bgra));
  const Image rgba = LoadImage(dir + "/rgba.png");
  const Image rgb = LoadImage((cv::imwrite(dir + "/rgb.png", MakeBgr8()), dir + "/rgb.png"));
  EXPECT_EQ(rgba.rgb, rgb.rgb);
  EXPECT_EQ(rgba.gray, rgb.gray);

  // Gray + alpha (the walnut's layout): gray is the first channel, alpha ignored. OpenCV
  // cannot write 2-channel PNGs, so the file is the walnut's own when present (OpenCV 4.6
  // decodes it as 4 channels B = G = R = gray, alpha).
  const std::string data = test::SharedDataDir();
  const std::string walnut = data + "/robovision_walnut_2016_10_24__17_43_17/images/image_camera01.png";
  if (!data.empty() && std::filesystem::exists(walnut)) {
    const cv::Mat raw = cv::imread(walnut, cv::IMREAD_UNCHANGED);
    ASSERT_TRUE(raw.channels() == 2 || raw.channels() == 4) << raw.channels();
    const Image w = LoadImage(walnut);
    ASSERT_EQ(w.width, raw.cols);
    for (int k = 0; k < 1000; ++k) {
      const int x = (k * 7919) % raw.cols, y = (k * 104729) % raw.rows;
      const size_t i = static_cast<size_t>(y) * raw.cols + x;
      const uint8_t g = raw.ptr<uint8_t>(y)[x * raw.channels()];
      EXPECT_EQ(w.gray[i], static_cast<float>(g));
      EXPECT_EQ(w.rgb[3 * i], g);
      EXPECT_EQ(w.rgb[3 * i + 2], g);
    }
  }

  // 16-bit gray: 65535 -> 255, 257 * k -> k.
  cv::Mat g16(1, 3, CV_16UC1);
  g16.at<uint16_t>(0, 0) = 65535;
  g16.at<uint16_t>(0, 1) = 257 * 100;
  g16.at<uint16_t>(0, 2) = 0;
  ASSERT_TRUE(cv::imwrite(dir + "/g16.png", g16));
  const Image gray16 = LoadImage(dir + "/g16.png");
  EXPECT_NEAR(gray16.gray[0], 255.0f, 1e-3);
  EXPECT_NEAR(gray16.gray[1], 100.0f, 1e-3);
  EXPECT_NEAR(gray16.gray[2], 0.0f, 1e-6);
  EXPECT_EQ(gray16.rgb[3], 100);
}

TEST(Image, ReadsSizeFromHeaders) {
  const std::string dir = test::TempDir();
  const cv::Mat m(37, 53, CV_8UC3, cv::Scalar(1, 2, 3));
  for (const char* ext : {".png", ".jpg", ".bmp", ".tif"}) {
    const std::string path = dir + "/size" + ext;
    ASSERT_TRUE(cv::imwrite(path, m)) << ext;
    int w = 0, h = 0;
    ReadImageSize(path, &w, &h);
    EXPECT_EQ(w, 53) << ext;
    EXPECT_EQ(h, 37) << ext;
  }
}

TEST(Image, MissingOrCorruptFileNamesThePath) {
  const std::string dir = test::TempDir();
  const std::string missing = dir + "/missing.png";
  for (int attempt = 0; attempt < 2; ++attempt) {
    try {
      int w, h;
      if (attempt == 0) LoadImage(missing); else ReadImageSize(missing, &w, &h);
      FAIL() << "no error for a missing file";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("cannot read image '" + missing + "'"), std::string::npos)
          << e.what();
    }
  }
  const std::string corrupt = dir + "/corrupt.png";
  std::ofstream(corrupt) << "not a png";
  EXPECT_THROW(LoadImage(corrupt), Error);
}

TEST(Image, ResizeAveragesAreas) {
  Image image;
  image.width = 4;
  image.height = 2;
  image.gray = {0, 2, 4, 6, 8, 10, 12, 14};
  image.rgb.assign(4 * 2 * 3, 0);
  for (size_t i = 0; i < 8; ++i) image.rgb[3 * i] = static_cast<uint8_t>(10 * i);
  const Image half = ResizeImage(image, 2, 1);
  ASSERT_EQ(half.gray.size(), 2u);
  EXPECT_FLOAT_EQ(half.gray[0], (0 + 2 + 8 + 10) / 4.0f);
  EXPECT_FLOAT_EQ(half.gray[1], (4 + 6 + 12 + 14) / 4.0f);
  EXPECT_EQ(half.rgb[0], (0 + 10 + 40 + 50) / 4);
  EXPECT_THROW(ResizeImage(image, 0, 1), Error);
}

}  // namespace
}  // namespace sdmvs
