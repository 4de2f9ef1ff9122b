#include "sdmvs/mvs/fusion/sky_mask.h"

#include <algorithm>
#include <cmath>
#include <deque>

#include "sdmvs/core/error.h"

namespace sdmvs {

void SkyMaskOptions::Check() const {
  Require(min_value >= 0 && min_value <= 1, "sky min_value must be in [0, 1]");
  Require(max_saturation >= 0 && max_saturation <= 1, "sky max_saturation must be in [0, 1]");
  Require(max_gradient >= 0 && std::isfinite(max_gradient), "sky max_gradient must be >= 0");
  Require(sparse_radius >= 0 && sparse_radius <= 64, "sky sparse_radius must be in 0..64 pixels");
  Require(edge_growth >= 0 && edge_growth <= 64, "sky edge_growth must be in 0..64 pixels");
}

bool IsSkyColour(const std::array<uint8_t, 3>& rgb, double min_value, double max_saturation) {
  const int r = rgb[0], g = rgb[1], b = rgb[2];
  const int hi = std::max({r, g, b}), lo = std::min({r, g, b});
  if (hi == 0 || hi < min_value * 255) return false;
  const double saturation = static_cast<double>(hi - lo) / hi;
  // Blue at least about as bright as red and green: an over-exposed sky is white, and JPEG's
  // chroma rounding leaves it a few levels warm or cold.
  const int tolerance = 10;
  return b + tolerance >= r && b + tolerance >= g && saturation <= max_saturation;
}

std::vector<uint8_t> SkyMask(int width, int height, const std::vector<uint8_t>& rgb,
                             const std::vector<Eigen::Vector2d>& sparse_pixels,
                             const SkyMaskOptions& options) {
  options.Check();
  const size_t n = static_cast<size_t>(std::max(0, width)) * std::max(0, height);
  std::vector<uint8_t> mask(n, 0);
  if (n == 0 || rgb.size() != 3 * n) return mask;
  std::vector<float> gray(n);
  for (size_t i = 0; i < n; ++i) gray[i] = (rgb[3 * i] + rgb[3 * i + 1] + rgb[3 * i + 2]) / 3.0f;

  // Sky-coloured pixels away from sparse support; candidates are also smooth.
  std::vector<uint8_t> coloured(n, 0), candidate(n, 0);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const size_t i = static_cast<size_t>(y) * width + x;
      if (!IsSkyColour({rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]}, options.min_value,
                       options.max_saturation)) {
        continue;
      }
      coloured[i] = 1;
      float gradient = 0;
      if (x > 0) gradient = std::max(gradient, std::abs(gray[i] - gray[i - 1]));
      if (x + 1 < width) gradient = std::max(gradient, std::abs(gray[i] - gray[i + 1]));
      if (y > 0) gradient = std::max(gradient, std::abs(gray[i] - gray[i - width]));
      if (y + 1 < height) gradient = std::max(gradient, std::abs(gray[i] - gray[i + width]));
      candidate[i] = gradient <= options.max_gradient;
    }
  }
  const int r = options.sparse_radius;
  for (const Eigen::Vector2d& p : sparse_pixels) {
    if (!p.allFinite()) continue;
    const int px = static_cast<int>(std::floor(p.x())), py = static_cast<int>(std::floor(p.y()));
    for (int y = std::max(0, py - r); y <= std::min(height - 1, py + r); ++y) {
      for (int x = std::max(0, px - r); x <= std::min(width - 1, px + r); ++x) {
        const size_t i = static_cast<size_t>(y) * width + x;
        candidate[i] = coloured[i] = 0;
      }
    }
  }

  // 4-connected breadth-first fill through `allowed` from the queued pixels, at most `steps`
  // steps from where each started (-1 = no limit).
  std::vector<int> distance(n, -1);
  std::deque<size_t> queue;
  auto fill = [&](const std::vector<uint8_t>& allowed, int steps) {
    while (!queue.empty()) {
      const size_t i = queue.front();
      queue.pop_front();
      if (steps >= 0 && distance[i] >= steps) continue;
      const int x = static_cast<int>(i % width), y = static_cast<int>(i / width);
      const size_t neighbours[4] = {x > 0 ? i - 1 : i, x + 1 < width ? i + 1 : i,
                                    y > 0 ? i - width : i, y + 1 < height ? i + width : i};
      for (size_t j : neighbours) {
        if (allowed[j] && !mask[j]) {
          mask[j] = 1;
          distance[j] = distance[i] + 1;
          queue.push_back(j);
        }
      }
    }
  };
  // Open to the top of the frame: the smooth candidates reached from the top row or from the
  // upper half of the left and right columns (a sky in a corner, behind branches).
  auto seed = [&](size_t i) {
    if (candidate[i] && !mask[i]) {
      mask[i] = 1;
      queue.push_back(i);
    }
  };
  for (int x = 0; x < width; ++x) seed(static_cast<size_t>(x));
  for (int y = 0; y < height / 2; ++y) {
    seed(static_cast<size_t>(y) * width);
    seed(static_cast<size_t>(y) * width + width - 1);
  }
  std::fill(distance.begin(), distance.end(), 0);
  fill(candidate, -1);
  // Then a few steps into sky-coloured pixels that are not smooth.
  std::fill(distance.begin(), distance.end(), 0);
  for (size_t i = 0; i < n; ++i) {
    if (mask[i]) queue.push_back(i);
  }
  fill(coloured, options.edge_growth);
  return mask;
}

}  // namespace sdmvs
