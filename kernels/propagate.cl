// propagate.cl — red/black checkerboard propagation with ACMMP's 8 fixed domains, joint view
// selection and refinement (DESIGN §3.4, §3.6 `--propagation acmmp`, §3.10).
//
// What it computes, per pixel of one colour ((x + y) & 1 == color): the 8 domain winners
// found by domains.cl (winners[8 * p + d], all of the other colour, so none is written by
// this launch) are scored against every source (a plane that several of them, or the pixel
// itself, carry bit for bit is scored once), view weights are drawn, the cheapest
// candidate replaces the current plane if it is cheaper and in range, then refinement runs
// with the same view weights.
// A source is ruled out once three candidates cost more than BAD_MATCH_COST against it: its
// sampling probability is then 0 whatever the other candidates cost (ViewWeights), so its
// weight is 0 and no aggregated cost reads it; the remaining candidates are not scored
// against it. Only when every source is ruled out (the weights fall back to the views used
// before) are the skipped costs those weights need computed. The result is the one of scoring
// everything, bit for bit; on the temple this skips 9-12 % of the update's evaluations.
//
// Defines: NUM_SOURCES, NUM_VIEW_SAMPLES, WINDOW_RADIUS, WINDOW_STEP, SIGMA_SPATIAL,
//          SIGMA_COLOR; REFINE_NONE (defined: skip refinement); SKIP_UNMATCHED (optional:
//          pixels whose window is flat at every level are left as they are).
// Launch: global (ceil(width / 2) rounded up, height rounded up), any local size; work-items
//         beyond the image return. Every row is visited for odd sizes too.

__kernel void CheckerboardUpdate(PROBLEM_ARGS, __global float4* planes, __global float* costs,
                                 __global uint* selected, __global uint* evaluations,
                                 __global const int* winners, int color,
                                 int iteration, uint rng_iteration, uint seed_lo, uint seed_hi,
                                 uint view_id) {
  MAKE_PROBLEM(pb);
  const int y = get_global_id(1);
  const int x = 2 * get_global_id(0) + ((y & 1) ^ color);
  if (y >= height || x >= width) return;
  const int center = y * width + x;
  uint evals = 0;

#ifdef SKIP_UNMATCHED
  // Not matched (flat at every level): C_ms = COST_MAX for every plane, so the pixel is never
  // output whatever it holds (the host defines SKIP_UNMATCHED only then); it keeps its plane,
  // cost and views. On the temple ~45 % of the pixels at min_texture 0.5. Known before the
  // window is built: its evaluation counter is still 0 (domains.cl SearchesDomains).
  if (evaluations[center] == 0u) return;
#endif
  RefPatch patch;
  BuildRefPatch(images, view_info, boundaries, x, y, &patch);

  int winner[NUM_CANDIDATES];
  for (int d = 0; d < NUM_CANDIDATES; ++d) winner[d] = winners[NUM_CANDIDATES * center + d];

  float photo[NUM_CANDIDATES * NUM_SOURCES];
  float extra[NUM_CANDIDATES * NUM_SOURCES];  // w_rp C_rp + w_pc C_pc
  // Propagation copies planes bit for bit, so two domains' winners often carry the same plane;
  // its costs at this pixel are then the same bits too (a cost is a function of the plane, the
  // pixel and the source only), and the earlier candidate's row is copied instead of scored.
  int same_as[NUM_CANDIDATES];
  int bad[NUM_SOURCES];     // candidates so far that cost more than BAD_MATCH_COST
  uint skipped[NUM_CANDIDATES];  // bit j: not scored against source j (ruled out)
  for (int j = 0; j < NUM_SOURCES; ++j) bad[j] = 0;
  for (int d = 0; d < NUM_CANDIDATES; ++d) {
    const float4 plane = winner[d] >= 0 ? planes[winner[d]] : (float4)(0.0f, 0.0f, -1.0f, 1.0f);
    same_as[d] = -1;
    skipped[d] = 0u;
    for (int e = 0; e < d && winner[d] >= 0; ++e) {
      if (winner[e] >= 0 && SamePlaneBits(plane, planes[winner[e]])) {
        same_as[d] = e;
        break;
      }
    }
    if (same_as[d] >= 0) {
      skipped[d] = skipped[same_as[d]];
      for (int j = 0; j < NUM_SOURCES; ++j) {
        photo[d * NUM_SOURCES + j] = photo[same_as[d] * NUM_SOURCES + j];
        extra[d * NUM_SOURCES + j] = extra[same_as[d] * NUM_SOURCES + j];
        bad[j] += photo[d * NUM_SOURCES + j] > BAD_MATCH_COST;
      }
      continue;
    }
    const float depth = winner[d] >= 0 ? PlaneDepthForTerms(&pb, x, y, plane) : 0.0f;
    PlaneInSource storage[NUM_SOURCES];
    const PlaneInSource* views =
        winner[d] >= 0 ? ProjectIntoSources(&pb, x, y, plane, depth, 0, storage) : 0;
    for (int j = 0; j < NUM_SOURCES; ++j) {
      float c = COST_MAX, g = 0.0f;
      if (winner[d] >= 0 && bad[j] >= RULED_OUT_BAD_MATCHES) {
        skipped[d] |= 1u << j;  // COST_MAX stands in: bad, like the cost it replaces
      } else if (winner[d] >= 0) {
        c = SourceCost(&patch, x, y, plane, src_params, view_info, images, j, ViewOf(views, j));
        g = ExtraCost(&pb, x, y, depth, ViewOf(views, j), j);
        evals += (uint)patch.matchable;
      }
      photo[d * NUM_SOURCES + j] = c;
      extra[d * NUM_SOURCES + j] = g;
      bad[j] += c > BAD_MATCH_COST;
    }
  }

  float prior[NUM_SOURCES];
  ViewPrior(selected, width, height, x, y, prior);
  RandomStream rng = MakeStream(seed_lo, seed_hi, view_id, (uint)center, rng_iteration, 1u);
  float weights[NUM_SOURCES];
  float weight_sum = ViewWeights(photo, prior, iteration, &rng, weights);
  if (!(weight_sum > 0.0f)) {
    // Every source looks occluded or mismatched: keep the views this pixel used before (all
    // of them if none), so the cost stays defined instead of dividing by zero.
    const uint bits = selected[center];
    weight_sum = 0.0f;
    uint needed = 0u;
    for (int j = 0; j < NUM_SOURCES; ++j) {
      weights[j] = bits == 0u ? 1.0f : (float)((bits >> j) & 1u);
      weight_sum += weights[j];
      if (weights[j] > 0.0f) needed |= 1u << j;
    }
    // These weights read sources that were ruled out: score the skipped pairs now.
    for (int d = 0; d < NUM_CANDIDATES; ++d) {
      if ((skipped[d] & needed) == 0u) continue;
      const float4 plane = planes[winner[d]];
      const float depth = PlaneDepthForTerms(&pb, x, y, plane);
      PlaneInSource storage[NUM_SOURCES];
      const PlaneInSource* views = ProjectIntoSources(&pb, x, y, plane, depth, 0, storage);
      for (int j = 0; j < NUM_SOURCES; ++j) {
        if (((skipped[d] & needed) >> j & 1u) == 0u) continue;
        photo[d * NUM_SOURCES + j] =
            SourceCost(&patch, x, y, plane, src_params, view_info, images, j, ViewOf(views, j));
        extra[d * NUM_SOURCES + j] = ExtraCost(&pb, x, y, depth, ViewOf(views, j), j);
        evals += (uint)patch.matchable;
      }
    }
  }

  int best = -1;
  float best_cost = FLT_MAX;
  float candidate_cost[NUM_CANDIDATES];
  for (int d = 0; d < NUM_CANDIDATES; ++d) {
    candidate_cost[d] = FLT_MAX;
    if (winner[d] < 0) continue;
    float acc = 0.0f;
    for (int j = 0; j < NUM_SOURCES; ++j) {
      if (weights[j] > 0.0f) {
        acc += weights[j] * (w_ms * photo[d * NUM_SOURCES + j] + extra[d * NUM_SOURCES + j]);
      }
    }
    acc /= weight_sum;
    acc = PriorAdjustedCost(&pb, &patch, x, y, planes[winner[d]], acc);
    candidate_cost[d] = acc;
    if (acc < best_cost) {
      best_cost = acc;
      best = d;
    }
  }

  // The current plane is scored with the same weights, the same way (WeightedCost sums
  // w_j (w_ms C_ms,j + extra_j) in source order, then divides): when a winner carries it, that
  // candidate's cost is the current cost.
  float4 plane = planes[center];
  int current_as = -1;
  for (int d = 0; d < NUM_CANDIDATES && current_as < 0; ++d) {
    if (winner[d] >= 0 && SamePlaneBits(plane, planes[winner[d]])) current_as = d;
  }
  float cost = current_as >= 0 ? candidate_cost[current_as]
                               : WeightedCost(&pb, &patch, x, y, plane, weights, weight_sum, &evals);
  if (best >= 0 && best_cost < cost) {
    const float4 candidate = planes[winner[best]];
    const float depth = DepthFromPlane(K, candidate, (float)x + 0.5f, (float)y + 0.5f);
    if (DepthInRange(&pb, depth)) {
      plane = candidate;
      cost = best_cost;
    }
  }

  RandomStream refine_rng = MakeStream(seed_lo, seed_hi, view_id, (uint)center, rng_iteration, 2u);
#if defined(REFINE_SPHERICAL)
  RefineSpherical(&pb, &patch, planes, x, y, &plane, &cost, weights, weight_sum, &refine_rng, &evals);
#elif defined(REFINE_GIPUMA)
  RefineGipuma(&pb, &patch, x, y, &plane, &cost, weights, weight_sum, &refine_rng, &evals);
#elif !defined(REFINE_NONE)
  RefineAcmmp(&pb, &patch, x, y, &plane, &cost, weights, weight_sum, &refine_rng, &evals);
#endif

  uint bits = 0u;
  for (int j = 0; j < NUM_SOURCES; ++j) {
    if (weights[j] > 0.0f) bits |= 1u << j;
  }
  planes[center] = plane;
  costs[center] = cost;
  selected[center] = bits;
  evaluations[center] += evals;
}
