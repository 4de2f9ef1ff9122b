#include "mvs/reference/update_reference.h"

#include <cfloat>
#include <cstring>

#include "mvs/reference/view_selection_reference.h"

namespace sdmvs::reference {

namespace {

Vec4 PlaneAt(const std::vector<float>& planes, int index) {
  const float* p = planes.data() + 4 * static_cast<size_t>(index);
  return {p[0], p[1], p[2], p[3]};
}

// kernels/common.cl SamePlaneBits: equal bits (-0 and 0 differ, NaN equals itself).
bool SamePlaneBits(const Vec4& a, const Vec4& b) {
  return std::memcmp(&a, &b, sizeof(Vec4)) == 0;
}

}  // namespace

UpdateSettings MakeUpdateSettings(const PatchMatchOptions& options, uint32_t view_id) {
  UpdateSettings settings;
  settings.num_view_samples = options.num_view_samples;
  settings.refinement = RefinementFromName(options.refine);
  settings.seed_lo = static_cast<uint32_t>(options.seed & 0xffffffffu);
  settings.seed_hi = static_cast<uint32_t>(options.seed >> 32);
  settings.view_id = view_id;
  settings.skip_unmatched = options.SkipsUnmatchedPixels();
  return settings;
}

void CheckerboardUpdatePixel(const ProblemView& pb, const UpdateSettings& settings, int x, int y,
                             int iteration, uint32_t rng_iteration, HypothesisBuffers* h) {
  const int S = pb.num_sources;
  const int center = y * pb.width + x;
  uint32_t evals = 0;
  if (settings.skip_unmatched && h->evaluations[center] == 0) return;
  const RefPatch patch = BuildRefPatch(pb, x, y);

  int winner[kNumCandidates];
  for (int d = 0; d < kNumCandidates; ++d) winner[d] = h->winners[kNumCandidates * center + d];

  std::vector<float> photo(kNumCandidates * S), extra(kNumCandidates * S);
  std::vector<int> bad(S, 0);                            // candidates so far costing > kBadMatchCost
  std::vector<uint32_t> skipped(kNumCandidates, 0u);     // bit j: not scored against source j
  const uint32_t matched = Matchable(patch, pb.window.min_ref_variance) ? 1u : 0u;
  // As in the kernel: a winner with the bits of an earlier winner's plane copies its row.
  for (int d = 0; d < kNumCandidates; ++d) {
    const Vec4 plane = winner[d] >= 0 ? PlaneAt(h->planes, winner[d]) : Vec4{0.0f, 0.0f, -1.0f, 1.0f};
    int same_as = -1;
    for (int e = 0; e < d && winner[d] >= 0 && settings.reuse_equal_planes; ++e) {
      if (winner[e] >= 0 && SamePlaneBits(plane, PlaneAt(h->planes, winner[e]))) {
        same_as = e;
        break;
      }
    }
    if (same_as >= 0) {
      skipped[d] = skipped[same_as];
      for (int j = 0; j < S; ++j) {
        photo[d * S + j] = photo[same_as * S + j];
        extra[d * S + j] = extra[same_as * S + j];
        bad[j] += photo[d * S + j] > kBadMatchCost;
      }
      continue;
    }
    for (int j = 0; j < S; ++j) {
      float c = kCostMax, g = 0.0f;
      if (winner[d] >= 0 && settings.skip_ruled_out_sources && bad[j] >= kRuledOutBadMatches) {
        skipped[d] |= 1u << j;  // kCostMax stands in: bad, like the cost it replaces
      } else if (winner[d] >= 0) {
        c = SourceCost(pb, patch, x, y, plane, j);
        g = ExtraCost(pb, x, y, plane, j);
        evals += matched;
      }
      photo[d * S + j] = c;
      extra[d * S + j] = g;
      bad[j] += c > kBadMatchCost;
    }
  }

  const std::vector<float> prior = ViewPrior(h->selected.data(), pb.width, pb.height, x, y, S);
  RandomStream rng(settings.seed_lo, settings.seed_hi, settings.view_id, static_cast<uint32_t>(center),
                   rng_iteration, 1u);
  std::vector<float> weights;
  float weight_sum = ViewWeights(photo, prior, S, settings.num_view_samples, iteration, &rng, &weights);
  if (!(weight_sum > 0.0f)) {
    // Every source looks occluded or mismatched: keep the views used before (all if none).
    const uint32_t bits = h->selected[center];
    weight_sum = 0.0f;
    uint32_t needed = 0u;
    for (int j = 0; j < S; ++j) {
      weights[j] = bits == 0u ? 1.0f : static_cast<float>((bits >> j) & 1u);
      weight_sum += weights[j];
      if (weights[j] > 0.0f) needed |= 1u << j;
    }
    // These weights read ruled-out sources: score the skipped pairs now.
    for (int d = 0; d < kNumCandidates; ++d) {
      if ((skipped[d] & needed) == 0u) continue;
      const Vec4 plane = PlaneAt(h->planes, winner[d]);
      for (int j = 0; j < S; ++j) {
        if (((skipped[d] & needed) >> j & 1u) == 0u) continue;
        photo[d * S + j] = SourceCost(pb, patch, x, y, plane, j);
        extra[d * S + j] = ExtraCost(pb, x, y, plane, j);
        evals += matched;
      }
    }
  }

  int best = -1;
  float best_cost = FLT_MAX;
  float candidate_cost[kNumCandidates];
  for (int d = 0; d < kNumCandidates; ++d) {
    candidate_cost[d] = FLT_MAX;
    if (winner[d] < 0) continue;
    float acc = 0.0f;
    for (int j = 0; j < S; ++j) {
      if (weights[j] > 0.0f) acc += weights[j] * (pb.w_ms * photo[d * S + j] + extra[d * S + j]);
    }
    acc /= weight_sum;
    acc = PriorAdjustedCost(pb, patch, x, y, PlaneAt(h->planes, winner[d]), acc);
    candidate_cost[d] = acc;
    if (acc < best_cost) {
      best_cost = acc;
      best = d;
    }
  }

  // The current plane, when a winner carries it: that candidate's cost (same weights, same sum).
  Vec4 plane = PlaneAt(h->planes, center);
  int current_as = -1;
  for (int d = 0; d < kNumCandidates && current_as < 0 && settings.reuse_equal_planes; ++d) {
    if (winner[d] >= 0 && SamePlaneBits(plane, PlaneAt(h->planes, winner[d]))) current_as = d;
  }
  float cost = current_as >= 0 ? candidate_cost[current_as]
                               : WeightedCost(pb, patch, x, y, plane, weights.data(), weight_sum, &evals);
  if (best >= 0 && best_cost < cost) {
    const Vec4 candidate = PlaneAt(h->planes, winner[best]);
    const float depth = DepthFromPlane(pb.K, candidate, static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
    if (DepthInRange(pb, depth)) {
      plane = candidate;
      cost = best_cost;
    }
  }

  RandomStream refine_rng(settings.seed_lo, settings.seed_hi, settings.view_id,
                          static_cast<uint32_t>(center), rng_iteration, 2u);
  switch (settings.refinement) {
    case Refinement::kSpherical:
      RefineSpherical(pb, patch, h->planes.data(), x, y, &plane, &cost, weights.data(), weight_sum,
                      &refine_rng, &evals);
      break;
    case Refinement::kGipuma:
      RefineGipuma(pb, patch, x, y, &plane, &cost, weights.data(), weight_sum, &refine_rng, &evals);
      break;
    case Refinement::kAcmmp:
      RefineAcmmp(pb, patch, x, y, &plane, &cost, weights.data(), weight_sum, &refine_rng, &evals);
      break;
    case Refinement::kNone:
      break;
  }

  uint32_t bits = 0u;
  for (int j = 0; j < S; ++j) {
    if (weights[j] > 0.0f) bits |= 1u << j;
  }
  float* out = h->planes.data() + 4 * static_cast<size_t>(center);
  out[0] = plane.x;
  out[1] = plane.y;
  out[2] = plane.z;
  out[3] = plane.w;
  h->costs[center] = cost;
  h->selected[center] = bits;
  h->evaluations[center] += evals;
}

}  // namespace sdmvs::reference
