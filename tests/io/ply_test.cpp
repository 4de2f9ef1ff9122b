// PLY: binary writer layout, round trips, ascii / big-endian / face-bearing inputs, .vis files.
#include "sdmvs/io/ply.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sdmvs/core/error.h"
#include "test_support.h"

namespace sdmvs {
namespace {

std::string FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

PointCloud MakeCloud() {
  PointCloud cloud;
  for (int i = 0; i < 5; ++i) {
    cloud.points.emplace_back(0.5f * i, -1.25f * i, 3.0f + i);
    cloud.normals.emplace_back(0.0f, i % 2 ? 1.0f : -1.0f, 0.0f);
    cloud.colors.push_back({static_cast<uint8_t>(10 * i), static_cast<uint8_t>(255 - i), 7});
    cloud.visibility.push_back({});
    for (int v = 0; v <= i; ++v) cloud.visibility.back().push_back(static_cast<uint32_t>(3 * v + i));
  }
  return cloud;
}

TEST(Ply, WriterHeaderAndLayout) {
  const std::string dir = test::TempDir();
  PointCloud cloud = MakeCloud();
  WritePly(dir + "/full.ply", cloud);
  const std::string bytes = FileBytes(dir + "/full.ply");
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 5\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  ASSERT_EQ(bytes.size(), header.size() + 5 * 27);
  // Second vertex: x = 0.5f (0x3F000000), little endian.
  const size_t v1 = header.size() + 27;
  EXPECT_EQ(static_cast<unsigned char>(bytes[v1 + 3]), 0x3F);
  EXPECT_EQ(static_cast<unsigned char>(bytes[v1 + 0]), 0x00);
  EXPECT_EQ(static_cast<unsigned char>(bytes[v1 + 24]), 10);   // red
  EXPECT_EQ(static_cast<unsigned char>(bytes[v1 + 25]), 254);  // green

  // Without normals and colours their properties are left out.
  cloud.normals.clear();
  cloud.colors.clear();
  WritePly(dir + "/xyz.ply", cloud);
  const std::string xyz = FileBytes(dir + "/xyz.ply");
  EXPECT_EQ(xyz.find("nx"), std::string::npos);
  EXPECT_EQ(xyz.find("red"), std::string::npos);
  EXPECT_EQ(xyz.size(), xyz.find("end_header\n") + 11 + 5 * 12);

  // Mismatched attribute sizes are refused.
  cloud.normals.resize(2);
  EXPECT_THROW(WritePly(dir + "/bad.ply", cloud), Error);
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad.ply"));
}

TEST(Ply, RoundTripWithVisibility) {
  const std::string dir = test::TempDir();
  const PointCloud cloud = MakeCloud();
  WritePlyVisibility(dir + "/sub/fused.ply", cloud);
  const PointCloud back = ReadPly(dir + "/sub/fused.ply");
  ASSERT_EQ(back.points.size(), 5u);
  EXPECT_EQ(back.points, cloud.points);
  EXPECT_EQ(back.normals, cloud.normals);
  EXPECT_EQ(back.colors, cloud.colors);
  EXPECT_EQ(ReadPlyVisibility(dir + "/sub/fused.ply.vis"), cloud.visibility);
  // .vis layout: uint64 count, then per point uint32 n and n uint32.
  const std::string vis = FileBytes(dir + "/sub/fused.ply.vis");
  EXPECT_EQ(vis.size(), 8u + 5 * 4 + (1 + 2 + 3 + 4 + 5) * 4);
  EXPECT_EQ(vis[0], 5);
  EXPECT_EQ(vis[8], 1);   // first list has one entry
  EXPECT_EQ(vis[12], 0);  // view 3*0+0
  // Truncated .vis files are errors naming the file.
  std::ofstream(dir + "/short.vis", std::ios::binary) << vis.substr(0, vis.size() - 2);
  try {
    ReadPlyVisibility(dir + "/short.vis");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("short.vis"), std::string::npos) << e.what();
  }
}

TEST(Ply, ReadsAsciiWithFacesAndOtherTypes) {
  const std::string path = test::TempDir() + "/mesh.ply";
  std::ofstream(path) << "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\n"
                      << "element vertex 3\r\nproperty float32 x\r\nproperty double y\r\n"
                      << "property int z\r\nproperty uint8 red\r\nproperty uchar green\r\n"
                      << "property uchar blue\r\nproperty float quality\r\n"
                      << "element face 2\r\nproperty list uchar int vertex_indices\r\n"
                      << "end_header\r\n"
                      << "1.5 2.25 -3 255 0 12 0.5\r\n0 0 0 1 2 3 1\r\n-1e-3 4 5 9 8 7 0\r\n"
                      << "3 0 1 2\r\n4 0 1 2 0\r\n";
  const PointCloud cloud = ReadPly(path);
  ASSERT_EQ(cloud.points.size(), 3u);
  EXPECT_EQ(cloud.points[0], Eigen::Vector3f(1.5f, 2.25f, -3.0f));
  EXPECT_EQ(cloud.points[2], Eigen::Vector3f(-1e-3f, 4.0f, 5.0f));
  EXPECT_TRUE(cloud.normals.empty());
  ASSERT_EQ(cloud.colors.size(), 3u);
  EXPECT_EQ(cloud.colors[0], (std::array<uint8_t, 3>{255, 0, 12}));
  EXPECT_EQ(cloud.colors[2], (std::array<uint8_t, 3>{9, 8, 7}));
}

TEST(Ply, VertexCountFromTheHeaderAlone) {
  const std::string dir = test::TempDir();
  const std::string written = dir + "/written.ply";
  WritePly(written, MakeCloud());
  EXPECT_EQ(ReadPlyVertexCount(written), 5u);
  EXPECT_EQ(ReadPlyVertexCount(written), ReadPly(written).points.size());
  // CRLF lines, faces after the vertices, and a body the count does not read.
  const std::string ascii = dir + "/ascii.ply";
  std::ofstream(ascii) << "ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty float x\r\n"
                       << "property float y\r\nproperty float z\r\nelement face 7\r\n"
                       << "property list uchar int vertex_indices\r\nend_header\r\nnot read\r\n";
  EXPECT_EQ(ReadPlyVertexCount(ascii), 3u);
  const std::string faces_only = dir + "/faces.ply";
  std::ofstream(faces_only) << "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n";
  EXPECT_EQ(ReadPlyVertexCount(faces_only), 0u);
  const std::string bad = dir + "/bad.ply";
  std::ofstream(bad) << "ply\nformat ascii 1.0\nelement vertex 3\n";  // no end_header
  try {
    ReadPlyVertexCount(bad);
    FAIL() << "a header without end_header was counted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadPlyVertexCount(dir + "/missing.ply"), Error);
}

void AppendBE(std::string* s, const void* p, size_t n) {
  const auto* b = static_cast<const unsigned char*>(p);
  for (size_t i = 0; i < n; ++i) s->push_back(static_cast<char>(b[n - 1 - i]));  // host is LE
}

TEST(Ply, ReadsBigEndianWithFaces) {
  const std::string path = test::TempDir() + "/be.ply";
  std::string bytes =
      "ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty double x\n"
      "property float y\nproperty float z\nproperty short nx\nproperty float ny\n"
      "property float nz\nelement face 1\nproperty list uchar uint vertex_indices\n"
      "element extra 1\nproperty ushort value\nend_header\n";
  for (int i = 0; i < 2; ++i) {
    const double x = 1.0 + i;
    const float y = -2.5f * (i + 1), z = 0.125f;
    const int16_t nx = static_cast<int16_t>(-i);
    const float ny = 1, nz = 0;
    AppendBE(&bytes, &x, 8);
    AppendBE(&bytes, &y, 4);
    AppendBE(&bytes, &z, 4);
    AppendBE(&bytes, &nx, 2);
    AppendBE(&bytes, &ny, 4);
    AppendBE(&bytes, &nz, 4);
  }
  bytes.push_back(3);
  for (uint32_t k = 0; k < 3; ++k) AppendBE(&bytes, &k, 4);
  const uint16_t extra = 7;
  AppendBE(&bytes, &extra, 2);
  { std::ofstream(path, std::ios::binary) << bytes; }
  const PointCloud cloud = ReadPly(path);
  ASSERT_EQ(cloud.points.size(), 2u);
  EXPECT_EQ(cloud.points[1], Eigen::Vector3f(2.0f, -5.0f, 0.125f));
  ASSERT_EQ(cloud.normals.size(), 2u);
  EXPECT_EQ(cloud.normals[1], Eigen::Vector3f(-1.0f, 1.0f, 0.0f));
  // Truncating the face list is detected.
  { std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() - 5); }
  try {
    ReadPly(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

TEST(Ply, KeepPointsKeepsOrderAndEveryAttribute) {
  PointCloud cloud;
  for (int i = 0; i < 5; ++i) {
    cloud.points.emplace_back(static_cast<float>(i), 0.0f, 0.0f);
    cloud.normals.emplace_back(0.0f, static_cast<float>(i), 0.0f);
    cloud.colors.push_back({static_cast<uint8_t>(i), 0, 0});
    cloud.visibility.push_back({static_cast<uint32_t>(i), 7u});
  }
  KeepPoints(&cloud, {1, 0, 1, 1, 0});
  ASSERT_EQ(cloud.points.size(), 3u);
  ASSERT_EQ(cloud.normals.size(), 3u);
  ASSERT_EQ(cloud.colors.size(), 3u);
  ASSERT_EQ(cloud.visibility.size(), 3u);
  const int kept[3] = {0, 2, 3};
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(cloud.points[k].x(), static_cast<float>(kept[k]));
    EXPECT_EQ(cloud.normals[k].y(), static_cast<float>(kept[k]));
    EXPECT_EQ(cloud.colors[k][0], kept[k]);
    EXPECT_EQ(cloud.visibility[k], (std::vector<uint32_t>{static_cast<uint32_t>(kept[k]), 7u}));
  }
  // Without normals, colours or views only the points.
  PointCloud bare;
  bare.points.resize(2);
  KeepPoints(&bare, {0, 1});
  EXPECT_EQ(bare.points.size(), 1u);
  EXPECT_TRUE(bare.normals.empty());
  EXPECT_THROW(KeepPoints(&bare, {1, 1}), Error);
}

TEST(Ply, RejectsBadFiles) {
  const std::string dir = test::TempDir();
  auto expect_error = [&](const std::string& name, const std::string& content) {
    const std::string path = dir + "/" + name;
    { std::ofstream(path, std::ios::binary) << content; }
    try {
      ReadPly(path);
      FAIL() << name;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  expect_error("notply.ply", "hello\n");
  expect_error("noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
  expect_error("noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n");
  expect_error("short.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                            "property float z\nend_header\n1 2 3\n4 5\n");
  expect_error("badnum.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                             "property float z\nend_header\n1 2 x3\n");
  expect_error("shortbin.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
                               "property float y\nproperty float z\nend_header\n" + std::string(20, '\0'));
  expect_error("badtype.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n");
  EXPECT_THROW(ReadPly(dir + "/missing.ply"), Error);
}

TEST(Ply, ReadsWalnutReference) {
  const std::string data = test::SharedDataDir();
  SDMVS_SKIP_IF_MISSING(data.empty(), "no shared data");
  const std::string path = data + "/robovision_walnut_2016_10_24__17_43_17/reference/reference.ply";
  SDMVS_SKIP_IF_MISSING(!std::filesystem::exists(path), "no walnut reference");
  const PointCloud cloud = ReadPly(path);
  ASSERT_EQ(cloud.points.size(), 42114u);
  EXPECT_EQ(cloud.normals.size(), 42114u);
  EXPECT_EQ(cloud.colors.size(), 42114u);
  // README: bounding box about (-0.019, -0.008, -0.001) to (0.023, 0.028, 0.041).
  Eigen::Vector3f lo = cloud.points[0], hi = cloud.points[0];
  for (const auto& p : cloud.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  EXPECT_NEAR(lo.x(), -0.019, 0.001);
  EXPECT_NEAR(lo.y(), -0.008, 0.001);
  EXPECT_NEAR(lo.z(), -0.001, 0.001);
  EXPECT_NEAR(hi.x(), 0.023, 0.001);
  EXPECT_NEAR(hi.y(), 0.028, 0.001);
  EXPECT_NEAR(hi.z(), 0.041, 0.001);
  EXPECT_NEAR(cloud.normals[100].norm(), 1.0f, 1e-3);
  // Round trip through the binary writer keeps every vertex.
  const std::string out = test::TempDir() + "/walnut.ply";
  WritePly(out, cloud);
  const PointCloud back = ReadPly(out);
  EXPECT_EQ(back.points, cloud.points);
  EXPECT_EQ(back.normals, cloud.normals);
  EXPECT_EQ(back.colors, cloud.colors);
}

}  // namespace
}  // namespace sdmvs
