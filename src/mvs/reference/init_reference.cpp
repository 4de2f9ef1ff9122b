#include "mvs/reference/init_reference.h"

#include <algorithm>
#include <vector>

namespace sdmvs::reference {

InitResult InitHypothesis(const ProblemView& pb, int x, int y, bool use_init, const float* init_depth,
                          const float* init_normal, uint32_t rng_iteration, uint32_t seed_lo,
                          uint32_t seed_hi, uint32_t view_id, SourceTerms* keep) {
  const int S = pb.num_sources;
  const int center = y * pb.width + x;
  const int num_pixels = pb.width * pb.height;
  const float u = static_cast<float>(x) + 0.5f, v = static_cast<float>(y) + 0.5f;
  const Vec3 ray = PixelRay(pb.K, u, v);

  RandomStream rng(seed_lo, seed_hi, view_id, static_cast<uint32_t>(center), rng_iteration, 0u);
  float depth;
  Vec3 n;
  if (use_init && init_depth[center] > 0.0f) {
    depth = std::min(std::max(init_depth[center], pb.depth_min), pb.depth_max);
    n = {init_normal[center], init_normal[num_pixels + center], init_normal[2 * num_pixels + center]};
    if (!(Dot(n, n) > 0.0f)) n = {-ray.x, -ray.y, -ray.z};
    if (Dot(n, ray) > 0.0f) n = {-n.x, -n.y, -n.z};
    n = Normalize(n);
  } else {
    depth = pb.depth_min + rng.NextUniform() * (pb.depth_max - pb.depth_min);
    n = RandomNormal(&rng, ray);
  }
  InitResult r;
  r.plane = {n.x, n.y, n.z, PlaneDistance(pb.K, n, u, v, depth)};

  const RefPatch patch = BuildRefPatch(pb, x, y);
  std::vector<float> c(S);
  int valid = 0;
  if (keep != nullptr) {
    keep->ms.assign(S, 0.0f);
    keep->rp.assign(S, 0.0f);
    keep->pc.assign(S, 0.0f);
  }
  for (int j = 0; j < S; ++j) {
    const float ms = SourceCost(pb, patch, x, y, r.plane, j);
    if (ms < kCostMax) ++valid;
    if (keep != nullptr) {
      keep->ms[j] = ms;
      keep->rp[j] = pb.geometric ? SourceGeometricCost(pb, x, y, r.plane, j) : 0.0f;
      keep->pc[j] = SourcePhotoConsistency(pb, x, y, r.plane, j);
      c[j] = AggregatedFromTerms(pb, ms, keep->rp[j], keep->pc[j]);
    } else {
      c[j] = pb.w_ms * ms + ExtraCost(pb, x, y, r.plane, j);
    }
  }
  uint32_t bits = 0u;
  float cost = InitCostAndViews(c, valid, &bits);
  cost = PriorAdjustedCost(pb, patch, x, y, r.plane, cost);
  r.cost = cost;
  r.selected = bits;
  r.evaluations = Matchable(patch, pb.window.min_ref_variance) ? static_cast<uint32_t>(S) : 0u;
  r.sample_lanes = SampledLanes(patch, pb.window.min_ref_variance);
  return r;
}

float InitCostAndViews(const std::vector<float>& c, int valid, uint32_t* bits) {
  const int S = static_cast<int>(c.size());
  // k smallest by insertion into a sorted copy, as the kernel does.
  std::vector<float> sorted(S);
  for (int j = 0; j < S; ++j) {
    const float value = c[j];
    int i = j;
    while (i > 0 && sorted[i - 1] > value) {
      sorted[i] = sorted[i - 1];
      --i;
    }
    sorted[i] = value;
  }
  const int k = std::min(kInitTopK, std::max(valid, 1));
  float cost = 0.0f;
  for (int i = 0; i < k; ++i) cost += sorted[i];
  cost /= static_cast<float>(k);
  *bits = 0u;
  if (valid > 0) {
    for (int j = 0; j < S; ++j) {
      if (c[j] <= sorted[k - 1]) *bits |= 1u << j;
    }
  }
  return cost;
}

void RescoreHypothesis(const ProblemView& pb, int x, int y, const Vec4& plane, const float* ms,
                       float* cost, uint32_t* bits) {
  const int S = pb.num_sources;
  std::vector<float> c(S);
  int valid = 0;
  for (int j = 0; j < S; ++j) {
    if (ms[j] < kCostMax) ++valid;
    const float rp = pb.geometric ? SourceGeometricCost(pb, x, y, plane, j) : 0.0f;
    const float pc = pb.w_pc > 0.0f ? SourcePhotoConsistency(pb, x, y, plane, j) : 0.0f;
    c[j] = AggregatedFromTerms(pb, ms[j], rp, pc);
  }
  *cost = InitCostAndViews(c, valid, bits);
  if (pb.prior != nullptr) *cost = PriorAdjustedCost(pb, BuildRefPatch(pb, x, y), x, y, plane, *cost);
}

std::array<float, 3> MeanTermsOverSelected(const SourceTerms& terms, uint32_t bits) {
  float ms = 0.0f, rp = 0.0f, pc = 0.0f;
  int n = 0;
  for (size_t j = 0; j < terms.ms.size(); ++j) {
    if (bits != 0u && !((bits >> j) & 1u)) continue;
    ms += terms.ms[j];
    rp += terms.rp[j];
    pc += terms.pc[j];
    ++n;
  }
  const float inv = 1.0f / static_cast<float>(std::max(n, 1));
  return {ms * inv, rp * inv, pc * inv};
}

}  // namespace sdmvs::reference
