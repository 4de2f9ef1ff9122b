#include "sampling/sampling_ceiling_reference.h"

#include <algorithm>
#include <cmath>

namespace sdmvs::reference {

namespace {

constexpr int kRadius = 5, kStep = 2, kCount = 36;

// 32-bit integer hash (lowbias32): the noise needs no more than a well-mixed counter.
uint32_t Mix(uint32_t v) {
  v ^= v >> 16;
  v *= 0x7feb352du;
  v ^= v >> 15;
  v *= 0x846ca68bu;
  v ^= v >> 16;
  return v;
}

// The kernel's bilinear sample at corner-relative (qx, qy): SampleCorner8 in common.cl.
float SampleCorner(const std::vector<float>& image, int width, int height, float qx, float qy) {
  const float px = std::min(std::max(qx, 0.0f), static_cast<float>(width - 1));
  const float py = std::min(std::max(qy, 0.0f), static_cast<float>(height - 1));
  const int x0 = std::min(static_cast<int>(px), std::max(width - 2, 0));
  const int y0 = std::min(static_cast<int>(py), std::max(height - 2, 0));
  const float ax = px - static_cast<float>(x0), ay = py - static_cast<float>(y0);
  const size_t i = static_cast<size_t>(y0) * width + x0;
  const size_t row = height > 1 ? width : 0;
  const float a = image[i], b = image[i + 1], c = image[i + row], d = image[i + row + 1];
  const float top = std::fma(ax, b - a, a), bottom = std::fma(ax, d - c, c);
  return std::fma(ay, bottom - top, top);
}

}  // namespace

std::vector<float> SamplingCeilingImage(int width, int height, uint32_t seed) {
  std::vector<float> image(static_cast<size_t>(width) * height + kSamplingImagePadding, 0.0f);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const uint32_t n = Mix(seed * 0x9e3779b9u ^ Mix(static_cast<uint32_t>(y) * 65536u + x));
      const double noise = static_cast<double>(n >> 8) / 16777216.0 - 0.5;
      const double v = 128.0 + 60.0 * std::sin(0.31 * x + 0.17 * y) +
                       40.0 * std::sin(0.13 * x - 0.29 * y + 1.0) + 20.0 * noise;
      image[static_cast<size_t>(y) * width + x] = static_cast<float>(std::clamp(v, 0.0, 255.0));
    }
  }
  return image;
}

std::vector<float> SamplingQuadImage(const std::vector<float>& image, int width, int height) {
  const size_t n = static_cast<size_t>(width) * height;
  std::vector<float> quads(4 * n, 0.0f);
  for (size_t i = 0; i < n; ++i) {
    const size_t corners[4] = {i, i + 1, i + width, i + width + 1};
    for (int c = 0; c < 4; ++c) quads[4 * i + c] = corners[c] < n ? image[corners[c]] : 0.0f;
  }
  return quads;
}

double SamplingCeilingCost(const std::vector<float>& image, int width, int height, int x, int y,
                           int num_hypotheses, int num_warps) {
  const float centre = image[static_cast<size_t>(y) * width + x];
  double value[kCount], mean_r = 0.0, sq_r = 0.0;
  int k = 0;
  for (int j = -kRadius; j <= kRadius; j += kStep) {
    for (int i = -kRadius; i <= kRadius; i += kStep) {
      value[k] = static_cast<double>(image[static_cast<size_t>(y + j) * width + x + i] - centre);
      mean_r += value[k] / kCount;
      sq_r += value[k] * value[k] / kCount;
      ++k;
    }
  }
  const double var_r = sq_r - mean_r * mean_r;
  const float fx = static_cast<float>(x), fy = static_cast<float>(y);
  double total = 0.0;
  for (int h = 0; h < num_hypotheses; ++h) {
    for (int s = 0; s < num_warps; ++s) {
      // SAMPLING_HOMOGRAPHY, float by float.
      const float alpha = 0.002f * static_cast<float>(h + 1), beta = 0.003f * static_cast<float>(s + 1);
      const float h0 = (1.0f + alpha) + fx * 1e-7f, h1 = beta;
      const float h2 = (3.0f + static_cast<float>(s)) + fx * 1e-4f, h3 = -beta;
      const float h4 = 1.0f - alpha, h5 = (2.0f + 0.5f * static_cast<float>(h)) + fy * 1e-4f;
      const float h6 = 1e-5f * static_cast<float>(s + 1) + fx * 1e-9f, h7 = 2e-5f * static_cast<float>(h + 1);
      const float h8 = 1.0f;
      const float g0 = h0 - 0.5f * h6, g1 = h1 - 0.5f * h7, g2 = h2 - 0.5f * h8;
      const float g3 = h3 - 0.5f * h6, g4 = h4 - 0.5f * h7, g5 = h5 - 0.5f * h8;
      double sum_mean = 0.0, sum_sq = 0.0, sum_cross = 0.0, shift = 0.0;
      int k = 0;
      for (int j = -kRadius; j <= kRadius; j += kStep) {
        for (int i = -kRadius; i <= kRadius; i += kStep) {
          const float pu = static_cast<float>(x + i) + 0.5f, pv = static_cast<float>(y + j) + 0.5f;
          const float iw = 1.0f / std::fma(h6, pu, std::fma(h7, pv, h8));
          const float v = SampleCorner(image, width, height, std::fma(g0, pu, std::fma(g1, pv, g2)) * iw,
                                       std::fma(g3, pu, std::fma(g4, pv, g5)) * iw);
          if (k == 0) shift = v;
          const double d = static_cast<double>(v) - shift;
          sum_mean += d / kCount;
          sum_sq += d * d / kCount;
          sum_cross += d * value[k] / kCount;
          ++k;
        }
      }
      const double ncc = (sum_cross - sum_mean * mean_r) /
                         std::sqrt(var_r * (sum_sq - sum_mean * sum_mean) + 1e-12);
      total += std::clamp(1.0 - ncc, 0.0, 2.0);
    }
  }
  return total;
}

}  // namespace sdmvs::reference
