// Boundary distances (DESIGN §3.2): the scalar twin against hand-checked values and a brute
// force walk, and kernels/boundary.cl against the twin on every test device. Tolerance: exact
// equality everywhere (integer counts).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>

#include "cl/context.h"
#include "sdmvs/core/error.h"
#include "sdmvs/seg/boundary_distances.h"
#include "mvs/depth/boundary_kernel.h"
#include "test_support.h"

namespace sdmvs {
namespace {

LabelMap MakeMap(int width, int height, std::vector<uint16_t> labels) {
  LabelMap map;
  map.width = width;
  map.height = height;
  map.labels = std::move(labels);
  return map;
}

// Walks from (x, y) in direction (dx, dy) while the label stays the same: the definition,
// independent of the two-pass run-length formulation of the twin and the kernel.
int BruteForceDistance(const LabelMap& map, int x, int y, int dx, int dy) {
  int count = 0;
  for (int cx = x + dx, cy = y + dy; cx >= 0 && cy >= 0 && cx < map.width && cy < map.height;
       cx += dx, cy += dy) {
    if (map.at(cx, cy) != map.at(x, y)) break;
    ++count;
  }
  return std::min(count, 255);
}

// Random axis-aligned rectangles painted over each other (later ones on top), with labels up
// to 65535 and some rectangles wider / taller than the 255 cap.
LabelMap RandomRectangles(int width, int height, uint32_t seed) {
  std::mt19937 rng(seed);
  LabelMap map = MakeMap(width, height, std::vector<uint16_t>(static_cast<size_t>(width) * height, 0));
  std::uniform_int_distribution<int> label(0, 65535);
  const int count = 3 + (width * height) / 400;
  for (int r = 0; r < count; ++r) {
    std::uniform_int_distribution<int> x0(0, width - 1), y0(0, height - 1);
    const int ax = x0(rng), ay = y0(rng);
    std::uniform_int_distribution<int> w(1, std::max(1, r % 5 == 0 ? width : width / 3));
    std::uniform_int_distribution<int> h(1, std::max(1, r % 7 == 0 ? height : height / 3));
    const int bx = std::min(width, ax + w(rng)), by = std::min(height, ay + h(rng));
    const uint16_t value = r == 1 ? 65535 : static_cast<uint16_t>(label(rng));
    for (int y = ay; y < by; ++y) {
      for (int x = ax; x < bx; ++x) map.labels[static_cast<size_t>(y) * width + x] = value;
    }
  }
  return map;
}

void ExpectEqualMaps(const BoundaryDistanceMap& actual, const BoundaryDistanceMap& expected,
                     int width, const std::string& what) {
  ASSERT_EQ(actual.size(), expected.size()) << what;
  int mismatches = 0;
  for (size_t i = 0; i < expected.size() && mismatches < 5; ++i) {
    if (actual[i] != expected[i]) {
      ++mismatches;
      ADD_FAILURE() << what << ": pixel (" << i % width << ", " << i / width << ") got {"
                    << int(actual[i][0]) << "," << int(actual[i][1]) << "," << int(actual[i][2])
                    << "," << int(actual[i][3]) << "} expected {" << int(expected[i][0]) << ","
                    << int(expected[i][1]) << "," << int(expected[i][2]) << "," << int(expected[i][3])
                    << "}";
    }
  }
}

// 5x3 map worked out by hand; each entry is {d_l, d_r, d_u, d_d}.
//   1 1 2 2 2
//   1 3 3 2 2
//   0 0 3 3 2
const LabelMap kTiny = MakeMap(5, 3, {1, 1, 2, 2, 2,  //
                                      1, 3, 3, 2, 2,  //
                                      0, 0, 3, 3, 2});
const BoundaryDistanceMap kTinyExpected = {
    {0, 1, 0, 1}, {1, 0, 0, 0}, {0, 2, 0, 0}, {1, 1, 0, 1}, {2, 0, 0, 2},
    {0, 0, 1, 0}, {0, 1, 0, 0}, {1, 0, 0, 1}, {0, 1, 1, 0}, {1, 0, 1, 1},
    {0, 1, 0, 0}, {1, 0, 0, 0}, {0, 1, 1, 0}, {1, 0, 0, 0}, {0, 0, 2, 0}};

// A 300-pixel row and column of one label: distances count up to the cap and stay there.
BoundaryDistanceMap LongRunExpected(int length, bool horizontal) {
  BoundaryDistanceMap expected(length);
  for (int i = 0; i < length; ++i) {
    const uint8_t before = static_cast<uint8_t>(std::min(i, 255));
    const uint8_t after = static_cast<uint8_t>(std::min(length - 1 - i, 255));
    expected[i] = horizontal ? std::array<uint8_t, 4>{before, after, 0, 0}
                             : std::array<uint8_t, 4>{0, 0, before, after};
  }
  return expected;
}

TEST(BoundaryDistancesReference, HandCheckedTinyMap) {
  ExpectEqualMaps(BoundaryDistancesReference(kTiny), kTinyExpected, kTiny.width, "twin");
}

TEST(BoundaryDistancesReference, LongRunsAreCappedAt255) {
  const LabelMap row = MakeMap(300, 1, std::vector<uint16_t>(300, 7));
  const LabelMap column = MakeMap(1, 300, std::vector<uint16_t>(300, 0));
  ExpectEqualMaps(BoundaryDistancesReference(row), LongRunExpected(300, true), 300, "row");
  ExpectEqualMaps(BoundaryDistancesReference(column), LongRunExpected(300, false), 1, "column");
}

TEST(BoundaryDistancesReference, MatchesBruteForceOnRandomMaps) {
  for (const auto& [w, h, seed] : {std::array<int, 3>{37, 29, 1}, {300, 19, 2}, {13, 280, 3}, {1, 1, 4}}) {
    const LabelMap map = RandomRectangles(w, h, seed);
    BoundaryDistanceMap expected(map.labels.size());
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        expected[static_cast<size_t>(y) * w + x] = {
            static_cast<uint8_t>(BruteForceDistance(map, x, y, -1, 0)),
            static_cast<uint8_t>(BruteForceDistance(map, x, y, 1, 0)),
            static_cast<uint8_t>(BruteForceDistance(map, x, y, 0, -1)),
            static_cast<uint8_t>(BruteForceDistance(map, x, y, 0, 1))};
      }
    }
    ExpectEqualMaps(BoundaryDistancesReference(map), expected, w,
                    "random " + std::to_string(w) + "x" + std::to_string(h));
  }
}

TEST(BoundaryDistancesReference, RejectsInconsistentMaps) {
  EXPECT_THROW(BoundaryDistancesReference(MakeMap(0, 0, {})), Error);
  EXPECT_THROW(BoundaryDistancesReference(MakeMap(3, 2, {1, 2, 3})), Error);
}

class BoundaryKernel : public ::testing::Test {
 protected:
  void SetUp() override {
    devices_ = test::TestDevices();
    SDMVS_SKIP_IF_MISSING(devices_.empty(), "no OpenCL device");
  }
  std::vector<DeviceInfo> devices_;
};

TEST_F(BoundaryKernel, HandCheckedTinyMapAndCap) {
  for (const DeviceInfo& device : devices_) {
    SCOPED_TRACE(device.Describe());
    ocl::ClContext ctx(device);
    ExpectEqualMaps(ComputeBoundaryDistances(ctx, kTiny), kTinyExpected, kTiny.width, "kernel");
    const LabelMap row = MakeMap(300, 1, std::vector<uint16_t>(300, 65535));
    const LabelMap column = MakeMap(1, 300, std::vector<uint16_t>(300, 3));
    ExpectEqualMaps(ComputeBoundaryDistances(ctx, row), LongRunExpected(300, true), 300, "row");
    ExpectEqualMaps(ComputeBoundaryDistances(ctx, column), LongRunExpected(300, false), 1, "column");
  }
}

TEST_F(BoundaryKernel, MatchesTwinOnRandomMaps) {
  // Odd sizes (not multiples of the work-group size), single rows / columns, runs > 255.
  const std::vector<std::array<int, 2>> sizes = {{1, 1}, {1, 17}, {17, 1}, {37, 29},
                                                 {301, 263}, {513, 7}, {6, 400}};
  for (const DeviceInfo& device : devices_) {
    SCOPED_TRACE(device.Describe());
    ocl::ClContext ctx(device);
    uint32_t seed = 10;
    for (const auto& [w, h] : sizes) {
      const LabelMap map = RandomRectangles(w, h, ++seed);
      ExpectEqualMaps(ComputeBoundaryDistances(ctx, map), BoundaryDistancesReference(map), w,
                      "random " + std::to_string(w) + "x" + std::to_string(h));
    }
  }
}

// A tile inside a larger buffer (as in a pyramid atlas): the tile matches the twin of the tile
// alone, so the runs stop at the tile's border, and nothing outside the tile is written.
TEST_F(BoundaryKernel, TileOfALargerBuffer) {
  const int pitch = 50, rows = 40, tile_x = 5, tile_y = 3, w = 37, h = 29;
  const LabelMap tile = RandomRectangles(w, h, 99);
  std::vector<uint16_t> labels(static_cast<size_t>(pitch) * rows, 0);  // tile labels continue...
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) labels[(tile_y + y) * pitch + tile_x + x] = tile.at(x, y);
  }
  // ...into the surroundings with the same values, which must not extend the runs.
  for (int y = 0; y < h; ++y) {
    labels[(tile_y + y) * pitch + tile_x - 1] = tile.at(0, y);
    labels[(tile_y + y) * pitch + tile_x + w] = tile.at(w - 1, y);
  }
  const std::vector<uint8_t> sentinel(labels.size() * 4, 0xAB);
  for (const DeviceInfo& device : devices_) {
    SCOPED_TRACE(device.Describe());
    ocl::ClContext ctx(device);
    cl::Buffer d_labels(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                        labels.size() * sizeof(uint16_t), labels.data());
    cl::Buffer d_distances(ctx.context(), CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sentinel.size(),
                           const_cast<uint8_t*>(sentinel.data()));
    EnqueueBoundaryDistances(ctx, d_labels, d_distances, w, h, tile_y * pitch + tile_x, pitch);
    std::vector<uint8_t> out(sentinel.size());
    ctx.queue().enqueueReadBuffer(d_distances, CL_TRUE, 0, out.size(), out.data());

    const BoundaryDistanceMap expected = BoundaryDistancesReference(tile);
    BoundaryDistanceMap inside(expected.size());
    int outside_changed = 0;
    for (int y = 0; y < rows; ++y) {
      for (int x = 0; x < pitch; ++x) {
        const size_t i = static_cast<size_t>(y) * pitch + x;
        const bool in_tile = x >= tile_x && x < tile_x + w && y >= tile_y && y < tile_y + h;
        for (int c = 0; c < 4; ++c) {
          if (in_tile) {
            inside[static_cast<size_t>(y - tile_y) * w + (x - tile_x)][c] = out[4 * i + c];
          } else if (out[4 * i + c] != 0xAB) {
            ++outside_changed;
          }
        }
      }
    }
    ExpectEqualMaps(inside, expected, w, "tile");
    EXPECT_EQ(outside_changed, 0);
  }
}

}  // namespace
}  // namespace sdmvs
