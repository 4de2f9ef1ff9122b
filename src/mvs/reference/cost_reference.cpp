#include "mvs/reference/cost_reference.h"

#include <algorithm>
#include <cmath>

#include "mvs/reference/math_reference.h"

namespace sdmvs::reference {

namespace {
constexpr float kMinVariance = 1e-5f;
}  // namespace

float MinimalPatchShift(float neg, float pos, float reach) {
  const float lo = reach - neg, hi = pos - reach;
  const float shift = lo <= hi ? std::clamp(0.0f, lo, hi) : 0.5f * (pos - neg);
  return std::clamp(shift, -reach, reach);
}

std::array<float, 2> DeformedSides(const std::array<uint8_t, 4>& b, float L, float min_side) {
  const float dl = b[0], dr = b[1], du = b[2], dd = b[3];
  const float sum = dl + dr + du + dd;
  return {std::clamp(2.0f * L * (dl + dr) / sum, min_side, 4.0f * L),
          std::clamp(2.0f * L * (du + dd) / sum, min_side, 4.0f * L)};
}

void WindowLayout(const std::array<uint8_t, 4>& b, const WindowParams& window,
                  std::vector<float>* ox, std::vector<float>* oy, std::vector<float>* dist) {
  const int per_axis = window.SamplesPerAxis();
  const int max_samples = per_axis * per_axis;
  const float L = static_cast<float>(2 * window.radius + 1);
  float Lh = L, Lv = L, cx = 0.0f, cy = 0.0f;
  int nh = per_axis, nv = per_axis;
  if (window.deformed) {
    const float dl = b[0], dr = b[1], du = b[2], dd = b[3];
    const float sum = dl + dr + du + dd;
    const float nearest = std::min(std::min(dl, dr), std::min(du, dd));
    const bool deform = sum > 0.0f && (!window.only_crossing || nearest < static_cast<float>(window.radius));
    if (deform) {
      const std::array<float, 2> sides = DeformedSides(b, L, window.min_side);
      Lh = sides[0];
      Lv = sides[1];
      const float half_h = 0.5f * Lh - 0.5f, half_v = 0.5f * Lv - 0.5f;
      if (window.paper_offset) {
        if (dl + dr > 0.0f) cx = std::clamp((dr - dl) / (dl + dr) * 0.5f * Lh, -half_h, half_h);
        if (du + dd > 0.0f) cy = std::clamp((dd - du) / (du + dd) * 0.5f * Lv, -half_v, half_v);
      } else {
        cx = MinimalPatchShift(dl, dr, half_h);
        cy = MinimalPatchShift(du, dd, half_v);
      }
      if (Lh != Lv) {
        nh = std::clamp(static_cast<int>(std::rint(static_cast<float>(per_axis) * std::sqrt(Lh / Lv))), 1, max_samples);
        nv = std::max(1, std::min(max_samples / nh, max_samples));
      }
    }
  }
  const float sh = nh > 1 ? (Lh - 1.0f) / static_cast<float>(nh - 1) : 0.0f;
  const float sv = nv > 1 ? (Lv - 1.0f) / static_cast<float>(nv - 1) : 0.0f;
  const float scale_h = L / Lh, scale_v = L / Lv;
  ox->clear();
  oy->clear();
  dist->clear();
  for (int j = 0; j < nv; ++j) {
    const float dy = (static_cast<float>(j) - 0.5f * static_cast<float>(nv - 1)) * sv;
    for (int i = 0; i < nh; ++i) {
      const float dx = (static_cast<float>(i) - 0.5f * static_cast<float>(nh - 1)) * sh;
      ox->push_back(cx + dx);
      oy->push_back(cy + dy);
      dist->push_back(std::sqrt(dx * scale_h * dx * scale_h + dy * scale_v * dy * scale_v));
    }
  }
}

RefPatch BuildRefPatch(const Pyramid& ref, const std::vector<std::vector<std::array<uint8_t, 4>>>& boundaries,
                       int x, int y, const WindowParams& window) {
  const float spatial_scale = 1.0f / (2.0f * window.sigma_spatial * window.sigma_spatial);
  const float color_scale = 1.0f / (2.0f * window.sigma_color * window.sigma_color);
  RefPatch patch(window.scales);
  for (int level = 0; level < window.scales; ++level) {
    const PyramidLevel& L = ref.levels[level];
    const float* image = ref.data.data() + L.offset;
    const float scale = 1.0f / static_cast<float>(1 << level);
    const float u = (static_cast<float>(x) + 0.5f) * scale, v = (static_cast<float>(y) + 0.5f) * scale;
    std::array<uint8_t, 4> b{0, 0, 0, 0};
    if (window.deformed) {
      const int lx = std::min(x >> level, L.width - 1), ly = std::min(y >> level, L.height - 1);
      b = boundaries[level][ly * L.width + lx];
    }
    RefPatchLevel& p = patch[level];
    std::vector<float> dist;
    WindowLayout(b, window, &p.ox, &p.oy, &dist);
    const float centre = SampleBilinear(image, L.width, L.height, u, v);
    float sum_w = 0.0f;
    for (size_t k = 0; k < p.ox.size(); ++k) {
      const float val = SampleBilinear(image, L.width, L.height, u + p.ox[k], v + p.oy[k]) - centre;
      const float wgt = PortableExp(-dist[k] * spatial_scale - std::fabs(val) * color_scale);
      p.value.push_back(val);
      p.weight.push_back(wgt);
      sum_w += wgt;
    }
    const float inv = 1.0f / sum_w;
    float mean = 0.0f, sq = 0.0f;
    for (size_t k = 0; k < p.value.size(); ++k) {
      p.weight[k] *= inv;
      mean += p.weight[k] * p.value[k];
      sq += p.weight[k] * p.value[k] * p.value[k];
    }
    p.mean = mean;
    p.var = sq - mean * mean;
    if (level == 0 && window.multiscale_max_variance > 0 && p.var >= window.multiscale_max_variance) {
      patch.resize(1);
      break;
    }
  }
  return patch;
}

namespace {

// The kernel's source half runs SAMPLE_LANES samples at a time (kernels/cost.cl, float8): lane
// k of chunk c takes sample 8c + k, samples past the window's count are zero-weight entries at
// offset 0, and each lane keeps its own sums, reduced at the end by HorizontalSum8. Float
// addition does not associate, so the twin keeps the same lanes, order and reduction. The kernel
// runs a last chunk holding at most 4 samples as float4 (lanes 4..7 skipped); the twin still
// computes those padding lanes, which add exactly +-0 to sums that are never -0: same bits.
constexpr int kSampleLanes = 8;
using Lanes = std::array<float, kSampleLanes>;

// kernels/common.cl HorizontalSum8: (a.lo + a.hi), then (.lo + .hi), then x + y.
float HorizontalSum8(const Lanes& a) {
  const float b0 = a[0] + a[4], b1 = a[1] + a[5], b2 = a[2] + a[6], b3 = a[3] + a[7];
  const float c0 = b0 + b2, c1 = b1 + b3;
  return c0 + c1;
}

// One lane of kernels/common.cl SampleCorner8: (qx, qy) relative to the pixel corners, each
// interpolation one fused multiply-add. OpenCL's clamp is fmin(fmax(x, lo), hi), so a NaN
// coordinate samples the first column/row, as on the device. The corner stops one short of the
// last column and row as in the kernel (at the last one ax or ay is exactly 1). The right-hand
// neighbour is read at x0 + 1 only where x0 + 1 is inside the row, which gives the same value
// as the kernel's paired load: on a 1-pixel-wide level ax is exactly 0 and fma(0, b - a, a) = a.
float SampleCornerLane(const float* image, int width, int height, float qx, float qy) {
  const float px = std::fmin(std::fmax(qx, 0.0f), static_cast<float>(width - 1));
  const float py = std::fmin(std::fmax(qy, 0.0f), static_cast<float>(height - 1));
  const int x0 = std::min(static_cast<int>(px), std::max(width - 2, 0));
  const int y0 = std::min(static_cast<int>(py), std::max(height - 2, 0));
  const int x1 = std::min(x0 + 1, width - 1);
  const int y1 = std::min(y0 + 1, height - 1);
  const float ax = px - static_cast<float>(x0);
  const float ay = py - static_cast<float>(y0);
  const float a = image[y0 * width + x0], b = image[y0 * width + x1];
  const float c = image[y1 * width + x0], d = image[y1 * width + x1];
  const float top = std::fma(ax, b - a, a);
  const float bottom = std::fma(ax, d - c, c);
  return std::fma(ay, bottom - top, top);
}

// A level whose reference window is too flat to match (cost.cl: var < MIN_REF_VARIANCE).
bool FlatLevel(const RefPatchLevel& level, float min_ref_variance) {
  return level.var < std::max(min_ref_variance, kMinVariance);
}

}  // namespace

bool Matchable(const RefPatch& patch, float min_ref_variance) {
  bool matchable = false;
  for (const RefPatchLevel& level : patch) matchable |= !FlatLevel(level, min_ref_variance);
  return matchable;
}

int WindowSampleLanes(int count) {
  const int chunks = (count + kSampleLanes - 1) / kSampleLanes;
  const bool half_tail = count - (chunks - 1) * kSampleLanes <= kSampleLanes / 2;
  return half_tail ? (chunks - 1) * kSampleLanes + kSampleLanes / 2 : chunks * kSampleLanes;
}

uint32_t SampledLanes(const RefPatch& patch, float min_ref_variance) {
  uint32_t lanes = 0;
  for (const RefPatchLevel& level : patch) {
    if (!FlatLevel(level, min_ref_variance)) lanes += WindowSampleLanes(static_cast<int>(level.ox.size()));
  }
  return lanes;
}

float BilateralNccCost(const RefPatch& patch, int level, int x, int y, const Mat3& h,
                       const float* src, int src_width, int src_height, float min_ref_variance) {
  const RefPatchLevel& p = patch[level];
  if (FlatLevel(p, min_ref_variance)) return kCostMax;  // as cost.cl: before sampling
  const float up = static_cast<float>(1 << level), down = 1.0f / up;
  const Vec3 c = ApplyHomography(h, static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
  const float cu = c.x * down, cv = c.y * down;
  if (!(c.z > 0.0f) || !(cu >= 0.0f) || !(cu < static_cast<float>(src_width)) || !(cv >= 0.0f) ||
      !(cv < static_cast<float>(src_height))) {
    return kCostMax;
  }
  const float u = (static_cast<float>(x) + 0.5f) * down, v = (static_cast<float>(y) + 0.5f) * down;
  // cost.cl: h's first two rows with the half-pixel shift folded in.
  const float half_up = 0.5f * up;
  const float g0 = h[0] - half_up * h[6], g1 = h[1] - half_up * h[7], g2 = h[2] - half_up * h[8];
  const float g3 = h[3] - half_up * h[6], g4 = h[4] - half_up * h[7], g5 = h[5] - half_up * h[8];
  const int count = static_cast<int>(p.ox.size());
  const int chunks = (count + kSampleLanes - 1) / kSampleLanes;
  Lanes sum_mean{}, sum_sq{}, sum_cross{};
  float shift = 0.0f;
  for (int chunk = 0; chunk < chunks; ++chunk) {
    for (int lane = 0; lane < kSampleLanes; ++lane) {
      const int k = chunk * kSampleLanes + lane;
      const bool sample = k < count;  // else a zero-weight padding entry at offset 0
      const float ox = sample ? p.ox[k] : 0.0f, oy = sample ? p.oy[k] : 0.0f;
      const float w = sample ? p.weight[k] : 0.0f, value = sample ? p.value[k] : 0.0f;
      const float pu = (u + ox) * up, pv = (v + oy) * up;
      const float iw = down / std::fma(h[6], pu, std::fma(h[7], pv, h[8]));
      float s = SampleCornerLane(src, src_width, src_height,
                                 std::fma(g0, pu, std::fma(g1, pv, g2)) * iw,
                                 std::fma(g3, pu, std::fma(g4, pv, g5)) * iw);
      if (k == 0) shift = s;  // shifting by a constant keeps the float sums well conditioned
      s -= shift;
      const float ws = w * s;
      sum_mean[lane] += ws;
      sum_sq[lane] = std::fma(ws, s, sum_sq[lane]);
      sum_cross[lane] = std::fma(ws, value, sum_cross[lane]);
    }
  }
  const float mean = HorizontalSum8(sum_mean), sq = HorizontalSum8(sum_sq),
              cross = HorizontalSum8(sum_cross);
  const float var = sq - mean * mean;
  if (var < kMinVariance) return kCostMax;
  const float cov = cross - mean * p.mean;
  const float ncc = cov / std::sqrt(p.var * var);
  return std::clamp(1.0f - ncc, 0.0f, kCostMax);
}

float SourceCost(const RefPatch& patch, const WindowParams& window, int x,
                 int y, const Vec4& plane, const float* source_params, const Pyramid& src) {
  // Every level flat: each BilateralNccCost returns before reading h (cost.cl skips it too).
  const Mat3 h = Matchable(patch, window.min_ref_variance) ? PlaneHomography(source_params, plane) : Mat3{};
  float sum = 0.0f;
  const int scales = static_cast<int>(patch.size());
  for (int level = 0; level < scales; ++level) {
    const PyramidLevel& L = src.levels[level];
    sum += BilateralNccCost(patch, level, x, y, h, src.data.data() + L.offset, L.width, L.height,
                            window.min_ref_variance);
  }
  return sum * (1.0f / static_cast<float>(scales));
}

float GeometricCost(const Intrinsics& Kr, int x, int y, const Vec4& plane, const float* sp,
                    const float* src_depth, int src_width, int src_height, float max_cost) {
  // cost.cl GeometricCost: through the packed B, k (forward) and C, e (back).
  const float u = static_cast<float>(x) + 0.5f, v = static_cast<float>(y) + 0.5f;
  const float depth = DepthFromPlane(Kr, plane, u, v);
  if (!(depth > 0.0f)) return max_cost;
  const float qz = std::fma(std::fma(sp[6], u, std::fma(sp[7], v, sp[8])), depth, sp[11]);
  if (!(qz > 0.0f)) return max_cost;
  const float iq = 1.0f / qz;
  const float us = std::fma(std::fma(sp[0], u, std::fma(sp[1], v, sp[2])), depth, sp[9]) * iq;
  const float vs = std::fma(std::fma(sp[3], u, std::fma(sp[4], v, sp[5])), depth, sp[10]) * iq;
  if (!(us >= 0.0f) || !(us < static_cast<float>(src_width)) || !(vs >= 0.0f) ||
      !(vs < static_cast<float>(src_height))) {
    return max_cost;
  }
  const float ds = src_depth[static_cast<int>(vs) * src_width + static_cast<int>(us)];
  if (!(ds > 0.0f)) return max_cost;
  const float wz = std::fma(std::fma(sp[22], us, std::fma(sp[23], vs, sp[24])), ds, -sp[27]);
  if (!(wz > 0.0f)) return max_cost;
  const float iw = 1.0f / wz;
  const float ub = std::fma(std::fma(sp[16], us, std::fma(sp[17], vs, sp[18])), ds, -sp[25]) * iw;
  const float vb = std::fma(std::fma(sp[19], us, std::fma(sp[20], vs, sp[21])), ds, -sp[26]) * iw;
  const float err = std::sqrt((u - ub) * (u - ub) + (v - vb) * (v - vb));
  return std::fmin(err, max_cost);
}

}  // namespace sdmvs::reference
