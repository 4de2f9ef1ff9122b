// A CPU point splatter: a coloured point cloud drawn through a pinhole camera into an RGB
// image, each point a square of pixels, nearer points hiding farther ones (a z-buffer). It
// needs no GPU and no display, so that a run's report and the documentation's pictures can be
// made wherever sdmvs runs. Each point's square covers the footprint of the cloud's typical
// point spacing at its depth, so that a surface sampled densely renders closed.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "sdmvs/core/camera.h"
#include "sdmvs/io/ply.h"

namespace sdmvs {

struct SplatOptions {
  // Pixels per side of each point's square; 0 = from the point spacing (SplatSpacing) and the
  // point's depth: 1.5 x its footprint, rounded up, at most max_point_size.
  int point_size = 0;
  int max_point_size = 7;                                // pixels
  // RGB of pixels no point covers: a dark grey, on which both dark points and bright ones
  // (a pale object, a white speck of sky) stand out.
  std::array<uint8_t, 3> background = {40, 40, 40};

  void Check() const;  // throws Error naming the field
};

struct SplatImage {
  int width = 0, height = 0;   // pixels
  std::vector<uint8_t> rgb;    // width * height * 3, row-major
  size_t points_drawn = 0;     // points in front of the camera and inside the image
  double spacing = 0;          // scene units: the point spacing the sizes came from

  // Share of pixels some point covers, 0..1.
  double Coverage(const std::array<uint8_t, 3>& background) const;
};

// The median distance from a point to its nearest neighbour, over at most `samples` points
// spread evenly through the cloud (scene units; 0 for fewer than 2 points).
double SplatSpacing(const PointCloud& cloud, size_t samples = 2000);

// Draws `cloud` (grey where it has no colours) through `camera`, at the camera's size.
SplatImage SplatPoints(const PointCloud& cloud, const Camera& camera, const SplatOptions& options);

// `camera` with its pose kept and its intrinsics changed so that the cloud (the 1st to 99th
// percentile of its projections, in front of the camera) fills a width x height frame up to a
// margin (a fraction of the frame per side): a zoom onto the object from where the camera stands.
Camera FitCameraToCloud(const Camera& camera, const PointCloud& cloud, int width, int height,
                        double margin = 0.05);

// PNG file bytes of an RGB image (width * height * 3 bytes, row-major).
std::vector<uint8_t> EncodeRgbPng(int width, int height, const std::vector<uint8_t>& rgb);

}  // namespace sdmvs
