#include "mvs/reference/cost_reference.h"

#include <algorithm>
#include <cmath>

namespace sdmvs::reference {

namespace {
constexpr float kMinVariance = 1e-5f;
}

RefPatch BuildRefPatch(const float* image, int width, int height, int x, int y,
                       const WindowParams& window) {
  RefPatch patch;
  const float centre = image[y * width + x];
  const float spatial_scale = 1.0f / (2.0f * window.sigma_spatial * window.sigma_spatial);
  const float color_scale = 1.0f / (2.0f * window.sigma_color * window.sigma_color);
  float sum_w = 0.0f;
  for (int dy = -window.radius; dy <= window.radius; dy += window.step) {
    const int yy = std::clamp(y + dy, 0, height - 1);
    for (int dx = -window.radius; dx <= window.radius; dx += window.step) {
      const int xx = std::clamp(x + dx, 0, width - 1);
      const float v = image[yy * width + xx] - centre;
      const float w = std::exp(-std::sqrt(static_cast<float>(dx * dx + dy * dy)) * spatial_scale -
                               std::fabs(v) * color_scale);
      patch.value.push_back(v);
      patch.weight.push_back(w);
      sum_w += w;
    }
  }
  const float inv = 1.0f / sum_w;
  float mean = 0.0f, sq = 0.0f;
  for (size_t i = 0; i < patch.value.size(); ++i) {
    patch.weight[i] *= inv;
    mean += patch.weight[i] * patch.value[i];
    sq += patch.weight[i] * patch.value[i] * patch.value[i];
  }
  patch.mean = mean;
  patch.var = sq - mean * mean;
  return patch;
}

float BilateralNccCost(const RefPatch& patch, const WindowParams& window, int x, int y,
                       const Mat3& h, const float* src, int src_width, int src_height) {
  const Vec3 c = ApplyHomography(h, static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
  if (!(c.z > 0.0f) || !(c.x >= 0.0f) || !(c.x < static_cast<float>(src_width)) ||
      !(c.y >= 0.0f) || !(c.y < static_cast<float>(src_height))) {
    return kCostMax;
  }
  float shift = 0.0f, mean = 0.0f, sq = 0.0f, cross = 0.0f;
  size_t k = 0;
  for (int dy = -window.radius; dy <= window.radius; dy += window.step) {
    for (int dx = -window.radius; dx <= window.radius; dx += window.step) {
      const Vec3 q = ApplyHomography(h, static_cast<float>(x + dx) + 0.5f,
                                     static_cast<float>(y + dy) + 0.5f);
      float s = SampleBilinear(src, src_width, src_height, q.x, q.y);
      if (k == 0) shift = s;
      s -= shift;
      const float w = patch.weight[k];
      mean += w * s;
      sq += w * s * s;
      cross += w * s * patch.value[k];
      ++k;
    }
  }
  const float var = sq - mean * mean;
  if (patch.var < std::max(window.min_ref_variance, kMinVariance) || var < kMinVariance) return kCostMax;
  const float cov = cross - mean * patch.mean;
  const float ncc = cov / std::sqrt(patch.var * var);
  return std::clamp(1.0f - ncc, 0.0f, kCostMax);
}

float GeometricCost(const Intrinsics& Kr, int x, int y, const Vec4& plane, const float* sp,
                    const float* src_depth, int src_width, int src_height, float max_cost) {
  const float u = static_cast<float>(x) + 0.5f, v = static_cast<float>(y) + 0.5f;
  const float depth = DepthFromPlane(Kr, plane, u, v);
  if (!(depth > 0.0f)) return max_cost;
  const Vec3 r = PixelRay(Kr, u, v);
  const Vec3 X{r.x * depth, r.y * depth, r.z * depth};
  const Vec3 Xs{sp[0] * X.x + sp[1] * X.y + sp[2] * X.z + sp[9],
                sp[3] * X.x + sp[4] * X.y + sp[5] * X.z + sp[10],
                sp[6] * X.x + sp[7] * X.y + sp[8] * X.z + sp[11]};
  if (!(Xs.z > 0.0f)) return max_cost;
  const float us = sp[12] * Xs.x / Xs.z + sp[14];
  const float vs = sp[13] * Xs.y / Xs.z + sp[15];
  if (!(us >= 0.0f) || !(us < static_cast<float>(src_width)) || !(vs >= 0.0f) ||
      !(vs < static_cast<float>(src_height))) {
    return max_cost;
  }
  const float ds = src_depth[static_cast<int>(vs) * src_width + static_cast<int>(us)];
  if (!(ds > 0.0f)) return max_cost;
  const Vec3 Y{(us - sp[14]) / sp[12] * ds, (vs - sp[15]) / sp[13] * ds, ds};
  const Vec3 Z{Y.x - sp[9], Y.y - sp[10], Y.z - sp[11]};
  const Vec3 Xr{sp[0] * Z.x + sp[3] * Z.y + sp[6] * Z.z, sp[1] * Z.x + sp[4] * Z.y + sp[7] * Z.z,
                sp[2] * Z.x + sp[5] * Z.y + sp[8] * Z.z};
  if (!(Xr.z > 0.0f)) return max_cost;
  const float ub = Kr.fx * Xr.x / Xr.z + Kr.cx;
  const float vb = Kr.fy * Xr.y / Xr.z + Kr.cy;
  const float err = std::sqrt((u - ub) * (u - ub) + (v - vb) * (v - vb));
  return std::fmin(err, max_cost);
}

}  // namespace sdmvs::reference
