// COLMAP dense-map container: byte-exact layout, round trip, validation of bad files.
#include "sdmvs/io/dense_map_io.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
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

std::string FloatBytesLE(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, 4);
  std::string s(4, '\0');
  for (int k = 0; k < 4; ++k) s[k] = static_cast<char>((bits >> (8 * k)) & 0xFF);
  return s;
}

TEST(DenseMapIo, WritesExactBytes) {
  DenseMap map(3, 2, 1);
  const float values[6] = {1.0f, -2.5f, 0.0f, 3.25f, 1e-3f, 100.0f};
  for (int i = 0; i < 6; ++i) map.data[i] = values[i];
  const std::string path = test::TempDir() + "/sub/dir/m.bin";  // writer creates the folders
  WriteDenseMap(path, map);
  std::string expected = "3&2&1&";
  for (float v : values) expected += FloatBytesLE(v);
  EXPECT_EQ(FileBytes(path), expected);
  // 1.0f is 0x3F800000: bytes 00 00 80 3F right after the header.
  const std::string bytes = FileBytes(path);
  EXPECT_EQ(static_cast<unsigned char>(bytes[8]), 0x80);
  EXPECT_EQ(static_cast<unsigned char>(bytes[9]), 0x3F);
  // No temporary file (<path>.tmp.<host>.<pid>) is left next to it.
  for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(path).parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path();
  }
}

TEST(DenseMapIo, RoundTripsPlanarMultiChannel) {
  DenseMap map(5, 4, 3);
  for (int c = 0; c < 3; ++c) {
    for (int y = 0; y < 4; ++y) {
      for (int x = 0; x < 5; ++x) map.At(x, y, c) = 100.0f * c + 10.0f * y + x + 0.125f;
    }
  }
  const std::string dir = test::TempDir();
  const std::string path = dir + "/n.bin";
  WriteDenseMap(path, map);
  EXPECT_TRUE(IsValidDenseMap(path));
  const DenseMap back = ReadDenseMap(path);
  EXPECT_EQ(back.width, 5);
  EXPECT_EQ(back.height, 4);
  EXPECT_EQ(back.channels, 3);
  EXPECT_EQ(back.data, map.data);
  // Planar: the second channel's first value follows the whole first plane.
  EXPECT_EQ(back.data[20], 100.125f);
  // Byte-exact after a second write.
  const std::string path2 = dir + "/n2.bin";
  WriteDenseMap(path2, back);
  EXPECT_EQ(FileBytes(path), FileBytes(path2));
}

void ExpectBad(const std::string& path, const std::string& content, const std::string& fragment) {
  { std::ofstream(path, std::ios::binary) << content; }
  EXPECT_FALSE(IsValidDenseMap(path)) << fragment;
  try {
    ReadDenseMap(path);
    FAIL() << "accepted a bad dense map: " << fragment;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(DenseMapIo, RejectsBadFiles) {
  const std::string dir = test::TempDir();
  const std::string four_floats(16, '\0');
  ExpectBad(dir + "/short.bin", "2&2&1&" + std::string(12, '\0'), "bytes");
  ExpectBad(dir + "/long.bin", "2&2&1&" + four_floats + "x", "bytes");
  ExpectBad(dir + "/letters.bin", "2&b&1&" + four_floats, "digits");
  ExpectBad(dir + "/negative.bin", "-2&2&1&" + four_floats, "digits");
  ExpectBad(dir + "/zero.bin", "0&2&1&", "positive");
  ExpectBad(dir + "/huge.bin", "99999999&99999999&1&", "large");
  ExpectBad(dir + "/nosep.bin", "2&2&1" + four_floats, "'&'");
  ExpectBad(dir + "/empty.bin", "", "digits");
  EXPECT_FALSE(IsValidDenseMap(dir + "/missing.bin"));
  EXPECT_THROW(ReadDenseMap(dir + "/missing.bin"), Error);
}

TEST(DenseMapIo, ReadsSharedGtDepth) {
  const std::string data = test::SharedDataDir();
  SDMVS_SKIP_IF_MISSING(data.empty(), "no shared data");
  const std::string path = data + "/middlebury2005_Art_halfsize/gt/view1.png.depth.bin";
  SDMVS_SKIP_IF_MISSING(!std::filesystem::exists(path), "no Art GT");
  const DenseMap map = ReadDenseMap(path);
  EXPECT_EQ(map.width, 695);
  EXPECT_EQ(map.height, 555);
  EXPECT_EQ(map.channels, 1);
  // README: view1 GT depth spans 24.8..76.2 units, 0 = unknown.
  float lo = 1e9f, hi = 0;
  for (float v : map.data) {
    if (v > 0) { lo = std::min(lo, v); hi = std::max(hi, v); }
  }
  EXPECT_NEAR(lo, 24.8, 0.1);
  EXPECT_NEAR(hi, 76.2, 0.1);
}

}  // namespace
}  // namespace sdmvs
