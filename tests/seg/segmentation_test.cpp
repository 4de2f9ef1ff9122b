// Built-in segmentations (graph, slic, none): every pixel labelled 1..n, boundaries where the
// image has a strong edge, and a plausible number of segments on real images (temple and Art;
// skipped when the shared data is absent). The count ranges bracket the counts measured with
// the default options (temple 25 graph / 47 slic, Art 71 / 76) by about a factor of three each
// way: they catch a broken scale (thousands of segments, or one) without pinning OpenCV.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <random>
#include <set>

#include "sdmvs/core/error.h"
#include "sdmvs/core/image.h"
#include "sdmvs/seg/instance_masks.h"
#include "test_support.h"

namespace sdmvs {
namespace {

// Pixel (x, y) lies left of the slanted edge x = split + 0.3 y. The edge is slanted because an
// axis-aligned perfect step, blurred by the segmentation's pre-smoothing, becomes a ramp of
// perfectly uniform 1-pixel columns that each stay a segment of their own (measured: 5
// segments on a 40x30 step image); real and rendered edges are never that uniform.
bool LeftOfEdge(int x, int y, int split) { return x < split + 0.3 * y; }

// Two flat regions (gray 60 | 190) with +-6 noise, separated by the slanted edge above.
Image TwoHalves(int width, int height, int split, bool colour) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> noise(-6, 6);
  Image image;
  image.width = width;
  image.height = height;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float v = (LeftOfEdge(x, y, split) ? 60.0f : 190.0f) + std::round(noise(rng));
      image.gray.push_back(v);
      if (colour) image.rgb.insert(image.rgb.end(), 3, static_cast<uint8_t>(v));
    }
  }
  return image;
}

void ExpectEveryPixelLabelled(const LabelMap& map, const Image& image) {
  ASSERT_EQ(map.width, image.width);
  ASSERT_EQ(map.height, image.height);
  ASSERT_EQ(map.labels.size(), static_cast<size_t>(image.width) * image.height);
  const std::set<uint16_t> labels(map.labels.begin(), map.labels.end());
  EXPECT_EQ(labels.count(0), 0u);
  // Labels are exactly 1..n.
  EXPECT_EQ(*labels.rbegin(), static_cast<uint16_t>(labels.size()));
}

// Pixels on the minority side of the edge of their segment: 0 when the segmentation follows
// the edge exactly.
int PixelsAcrossTheEdge(const LabelMap& map, int split) {
  std::map<uint16_t, std::array<int, 2>> sides;  // label -> pixels left, right
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) ++sides[map.at(x, y)][LeftOfEdge(x, y, split) ? 0 : 1];
  }
  int across = 0;
  for (const auto& [label, count] : sides) across += std::min(count[0], count[1]);
  return across;
}

// Two segments split along the edge. The graph method's pre-blur may shift its boundary by a
// pixel here and there (measured: 4 of 9600 pixels), so up to 0.2 % may lie across the edge.
// Without dissolving thin segments the blurred edge leaves strips (measured: 8 segments).
TEST(SegmentImage, GraphSplitsTwoFlatRegionsAtTheEdge) {
  for (bool colour : {true, false}) {
    SCOPED_TRACE(colour ? "colour" : "gray");
    const Image image = TwoHalves(120, 80, 47, colour);
    SegmentationOptions options;
    options.method = "graph";
    const LabelMap map = SegmentImage(image, options);
    ExpectEveryPixelLabelled(map, image);
    EXPECT_EQ(CountLabels(map), 2);
    EXPECT_LE(PixelsAcrossTheEdge(map, 47), 19);
    options.contrast_stretch = false;
    const LabelMap unstretched = SegmentImage(image, options);
    EXPECT_EQ(CountLabels(unstretched), 2);
    EXPECT_LE(PixelsAcrossTheEdge(unstretched, 47), 19);
    options.thin_segment_width = 0;
    EXPECT_GT(CountLabels(SegmentImage(image, options)), 2);
  }
}

TEST(SegmentImage, SlicCellsDoNotCrossAStrongEdge) {
  const Image image = TwoHalves(200, 120, 93, true);
  SegmentationOptions options;
  options.method = "slic";
  options.slic_region_size = 40;
  const LabelMap map = SegmentImage(image, options);
  ExpectEveryPixelLabelled(map, image);
  EXPECT_EQ(PixelsAcrossTheEdge(map, 93), 0);
  // About (200 * 120) / 40^2 = 15 cells.
  EXPECT_GE(CountLabels(map), 6);
  EXPECT_LE(CountLabels(map), 40);
}

TEST(SegmentImage, NoneIsOneLabelAndTinyImagesWork) {
  const Image image = TwoHalves(7, 3, 3, true);
  SegmentationOptions options;
  options.method = "none";
  EXPECT_EQ(SegmentImage(image, options).labels, std::vector<uint16_t>(21, 1));
  for (const char* method : {"graph", "slic"}) {
    options.method = method;
    ExpectEveryPixelLabelled(SegmentImage(image, options), image);
    const Image one = TwoHalves(1, 1, 1, true);
    ExpectEveryPixelLabelled(SegmentImage(one, options), one);
  }
  options.method = "auto";
  EXPECT_THROW(SegmentImage(image, options), Error);
}

TEST(SegmentImage, TooManySegmentsIsAnErrorNamingTheOption) {
  // Per-pixel noise with no merging: one segment per pixel, 300 * 300 > 65535.
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> value(0, 255);
  Image image;
  image.width = image.height = 300;
  for (int i = 0; i < 300 * 300; ++i) {
    for (int c = 0; c < 3; ++c) image.rgb.push_back(static_cast<uint8_t>(value(rng)));
  }
  SegmentationOptions options;
  options.method = "graph";
  options.graph_sigma = 0.01;
  options.graph_k = 0.001;
  options.graph_min_size = 0;
  try {
    SegmentImage(image, options);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--Segmentation.graph_k"), std::string::npos) << e.what();
  }
}

struct RealImage {
  const char* scene;
  const char* image;
  int graph_min, graph_max, slic_min, slic_max;
};

TEST(SegmentImage, PlausibleSegmentCountsOnRealImages) {
  const std::string data = test::SharedDataDir();
  SDMVS_SKIP_IF_MISSING(data.empty(), "shared data absent");
  const RealImage cases[] = {
      {"middlebury_templeSparseRing", "templeSR0001.png", 8, 80, 15, 150},
      {"middlebury2005_Art_halfsize", "view1.png", 24, 220, 25, 230},
  };
  for (const RealImage& c : cases) {
    const std::string path = data + "/" + c.scene + "/images/" + c.image;
    SDMVS_SKIP_IF_MISSING(!std::filesystem::exists(path), path << " absent");
    const Image image = LoadImage(path);
    SegmentationOptions options;
    options.method = "graph";
    const LabelMap graph = SegmentImage(image, options);
    ExpectEveryPixelLabelled(graph, image);
    EXPECT_GE(CountLabels(graph), c.graph_min) << c.scene;
    EXPECT_LE(CountLabels(graph), c.graph_max) << c.scene;
    options.method = "slic";
    const LabelMap slic = SegmentImage(image, options);
    ExpectEveryPixelLabelled(slic, image);
    EXPECT_GE(CountLabels(slic), c.slic_min) << c.scene;
    EXPECT_LE(CountLabels(slic), c.slic_max) << c.scene;
    std::cout << c.scene << ": graph " << CountLabels(graph) << " segments, slic "
              << CountLabels(slic) << "\n";
  }
}

}  // namespace
}  // namespace sdmvs
