// Sky masks on images built pixel by pixel: a smooth sky above a textured facade, a sky-coloured
// marker on the facade, a noisy strip of sky along the roof line, sparse observations in the
// sky, a textured sky-coloured region and the colour rule's boundaries.
#include <gtest/gtest.h>

#include <cstdlib>

#include "sdmvs/core/error.h"
#include "sdmvs/mvs/fusion/sky_mask.h"

namespace sdmvs {
namespace {

constexpr int kWidth = 60, kHeight = 40, kRoofRow = 15;

struct TestImage {
  std::vector<uint8_t> rgb = std::vector<uint8_t>(3 * kWidth * kHeight);
  void Set(int x, int y, int r, int g, int b) {
    uint8_t* p = &rgb[3 * (y * kWidth + x)];
    p[0] = static_cast<uint8_t>(r);
    p[1] = static_cast<uint8_t>(g);
    p[2] = static_cast<uint8_t>(b);
  }
};

// Rows 0..kRoofRow-1: an overcast sky brightening smoothly towards the roof line (1 gray level
// per row at most). Below: facade stone, a reddish texture with +-30 levels of noise; a
// sky-coloured 6x4 marker on it at (20..25, 25..28).
TestImage FacadeUnderSky() {
  TestImage image;
  std::srand(7);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      if (y < kRoofRow) {
        image.Set(x, y, 200 + y, 220 + y / 2, 250);
      } else {
        const int noise = std::rand() % 61 - 30;
        image.Set(x, y, 150 + noise, 120 + noise, 120 + noise);
      }
    }
  }
  for (int y = 25; y < 29; ++y) {
    for (int x = 20; x < 26; ++x) image.Set(x, y, 240, 244, 252);
  }
  return image;
}

TEST(SkyMask, SmoothSkyOpenToTheTopIsSkyTheFacadeAndAnEnclosedMarkerAreNot) {
  const TestImage image = FacadeUnderSky();
  const std::vector<uint8_t> mask = SkyMask(kWidth, kHeight, image.rgb, {});
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      ASSERT_EQ(mask[y * kWidth + x], y < kRoofRow ? 1 : 0) << x << "," << y;
    }
  }
}

TEST(SkyMask, GrowsIntoTheNoisySkyAlongTheRoofLineButNotIntoTheRoof) {
  // The three sky rows above the roof get +-8 levels of noise (not smooth, still sky-coloured):
  // the sky whose matching windows reach the roof. The mask grows into them from the smooth sky.
  TestImage image = FacadeUnderSky();
  for (int y = kRoofRow - 3; y < kRoofRow; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const int noise = (x + y) % 2 ? 8 : -8;
      image.Set(x, y, 200 + y + noise, 220 + y / 2 + noise, 245 + noise / 2);
    }
  }
  std::vector<uint8_t> mask = SkyMask(kWidth, kHeight, image.rgb, {});
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      ASSERT_EQ(mask[y * kWidth + x], y < kRoofRow ? 1 : 0) << x << "," << y;
    }
  }
  // Without growth the noisy rows (and the row above them, whose gradient they raise) stay
  // out of the mask.
  SkyMaskOptions no_growth;
  no_growth.edge_growth = 0;
  mask = SkyMask(kWidth, kHeight, image.rgb, {}, no_growth);
  EXPECT_EQ(mask[(kRoofRow - 5) * kWidth + 30], 1);
  for (int y = kRoofRow - 4; y < kRoofRow; ++y) EXPECT_EQ(mask[y * kWidth + 30], 0) << y;
}

TEST(SkyMask, SparseObservationsAreNeverSky) {
  // A sparse point at (30.5, 5.5): SfM found structure there (a lamp post against the sky).
  const TestImage image = FacadeUnderSky();
  const std::vector<uint8_t> mask =
      SkyMask(kWidth, kHeight, image.rgb, {Eigen::Vector2d(30.5, 5.5)});
  for (int y = 0; y < kRoofRow; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const bool near = std::abs(x - 30) <= 2 && std::abs(y - 5) <= 2;
      ASSERT_EQ(mask[y * kWidth + x], near ? 0 : 1) << x << "," << y;
    }
  }
}

TEST(SkyMask, TexturedOrColouredRegionsAreNotSky) {
  // A bright blue-white region with +-12 levels of texture reaching the top (a pale facade): no
  // smooth pixel to start from.
  TestImage textured = FacadeUnderSky();
  for (int y = 0; y < kRoofRow; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const int noise = (x + y) % 2 ? 12 : -12;
      textured.Set(x, y, 225 + noise, 230 + noise, 240 + noise);
    }
  }
  for (uint8_t m : SkyMask(kWidth, kHeight, textured.rgb, {})) ASSERT_EQ(m, 0);
  // Colour rule: bright, blue the brightest channel within 10 levels, weakly saturated.
  EXPECT_TRUE(IsSkyColour({235, 241, 253}, 0.88, 0.35));   // overcast sky
  EXPECT_TRUE(IsSkyColour({255, 255, 255}, 0.88, 0.35));   // over-exposed
  EXPECT_TRUE(IsSkyColour({255, 250, 246}, 0.88, 0.35));   // a few levels warm
  EXPECT_FALSE(IsSkyColour({173, 179, 211}, 0.88, 0.35));  // lit facade stone: too dark
  EXPECT_FALSE(IsSkyColour({255, 240, 200}, 0.88, 0.35));  // warm light: blue too low
  EXPECT_FALSE(IsSkyColour({60, 120, 250}, 0.88, 0.35));   // saturated blue (a sign)
  SkyMaskOptions bad;
  bad.max_gradient = -1;
  EXPECT_THROW(SkyMask(kWidth, kHeight, textured.rgb, {}, bad), Error);
  // A colour image of the wrong size gives an empty mask, not a crash.
  for (uint8_t m : SkyMask(kWidth, kHeight, std::vector<uint8_t>(10), {})) ASSERT_EQ(m, 0);
}

}  // namespace
}  // namespace sdmvs
