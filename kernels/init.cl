// init.cl — hypothesis initialisation (DESIGN §3.10 "Init").
//
// What it computes, per pixel: a plane — from the previous pass's depth and normal where that
// depth is valid (geometric passes), else depth ~ U(depth_min, depth_max) and a uniform random
// normal facing the camera — and its initial cost: the mean of the best k = min(4, #valid)
// per-source aggregated costs C_ag,j (problem.cl);
// selected views = the sources at or below the k-th best cost.
// With keep_terms (passes with an EM M-step) it also keeps every source's C_ms,j (source_costs)
// and writes the pixel's cost terms as ExportCostTerms (terms.cl) would compute them for the
// new state; RescoreHypotheses then gives the init cost and views under the weights the M-step
// chose, from the kept C_ms,j and C_rp,j, C_pc,j computed again (a projection and a read or
// two each), which is what a second InitHypotheses would give without a second NCC.
// sample_lanes: per pixel the window sample lanes one of its evaluations computes (RefPatch
// lanes, the same in every launch of a pass), so the host can count the samples of the pass.
//
// Defines: NUM_SOURCES, WINDOW_RADIUS, WINDOW_STEP, SIGMA_SPATIAL, SIGMA_COLOR.

#define INIT_TOP_K 4

// The init cost before the planar prior, mean of the k = min(INIT_TOP_K, max(valid, 1))
// smallest of the per-source aggregated costs c, and the selected views, the sources at or below
// the k-th smallest (none when no source is valid).
inline float InitCostAndViews(const float* c, int valid, uint* bits) {
  // k smallest by insertion into a sorted copy.
  float sorted[NUM_SOURCES];
  for (int j = 0; j < NUM_SOURCES; ++j) {
    float value = c[j];
    int i = j;
    while (i > 0 && sorted[i - 1] > value) {
      sorted[i] = sorted[i - 1];
      --i;
    }
    sorted[i] = value;
  }
  const int k = min(INIT_TOP_K, max(valid, 1));
  float cost = 0.0f;
  for (int i = 0; i < k; ++i) cost += sorted[i];
  cost /= (float)k;
  *bits = 0u;
  if (valid > 0) {
    for (int j = 0; j < NUM_SOURCES; ++j) {
      if (c[j] <= sorted[k - 1]) *bits |= 1u << j;
    }
  }
  return cost;
}

__kernel void InitHypotheses(PROBLEM_ARGS, __global float4* planes, __global float* costs,
                             __global uint* selected, __global uint* evaluations,
                             __global const float* init_depth, __global const float* init_normal,
                             int use_init, uint rng_iteration, uint seed_lo, uint seed_hi,
                             uint view_id, int keep_terms, __global float* source_costs,
                             __global float* terms, __global ushort* sample_lanes) {
  MAKE_PROBLEM(pb);
  const int x = get_global_id(0), y = get_global_id(1);
  if (x >= width || y >= height) return;
  const int center = y * width + x;
  const int num_pixels = width * height;
  const float u = (float)x + 0.5f, v = (float)y + 0.5f;
  const float3 ray = PixelRay(K, u, v);

  RandomStream rng = MakeStream(seed_lo, seed_hi, view_id, (uint)center, rng_iteration, 0u);
  float depth;
  float3 n;
  if (use_init && init_depth[center] > 0.0f) {
    depth = clamp(init_depth[center], depth_min, depth_max);
    n = (float3)(init_normal[center], init_normal[num_pixels + center],
                 init_normal[2 * num_pixels + center]);
    if (!(Dot3(n, n) > 0.0f)) n = -ray;
    if (Dot3(n, ray) > 0.0f) n = -n;
    n = Normalize3(n);
  } else {
    depth = depth_min + NextUniform(&rng) * (depth_max - depth_min);
    n = RandomNormal(&rng, ray);
  }
  const float4 plane = (float4)(n.x, n.y, n.z, PlaneDistance(K, n, u, v, depth));

  RefPatch patch;
  BuildRefPatch(images, view_info, boundaries, x, y, &patch);
  float c[NUM_SOURCES];
  int valid = 0;
  const float plane_depth = PlaneDepthForTerms(&pb, x, y, plane);
  PlaneInSource storage[NUM_SOURCES];
  uint bits;
  float cost;
  if (keep_terms) {
    // Every term of every source, unweighted, for the M-step (C_ms,j also for
    // RescoreHypotheses); the aggregated cost from them with ExtraCost's operations, so c[j]
    // has the same bits.
    float ms[NUM_SOURCES], rp[NUM_SOURCES], pc[NUM_SOURCES];
    const float3 m = PlaneReferenceTerm(src_params, plane);
    for (int j = 0; j < NUM_SOURCES; ++j) {
      ProjectPlaneInSource(src_params + j * SRC_PARAM_STRIDE, m, x, y, &storage[j]);
      ms[j] = SourceCost(&patch, x, y, plane, src_params, view_info, images, j, &storage[j]);
      rp[j] = pb.geometric ? SourceGeometricCost(&pb, x, y, plane_depth, j) : 0.0f;
      pc[j] = SourcePhotoConsistencyAt(&pb, x, y, storage[j].centre, j);
      if (ms[j] < COST_MAX) ++valid;
      c[j] = AggregatedFromTerms(&pb, ms[j], rp[j], pc[j]);
      source_costs[j * num_pixels + center] = ms[j];
    }
    cost = InitCostAndViews(c, valid, &bits);
    // ExportCostTerms's sums over the selected sources, in its order.
    float sum_ms = 0.0f, sum_rp = 0.0f, sum_pc = 0.0f;
    int count = 0;
    for (int j = 0; j < NUM_SOURCES; ++j) {
      if (bits != 0u && !((bits >> j) & 1u)) continue;
      sum_ms += ms[j];
      sum_rp += rp[j];
      sum_pc += pc[j];
      ++count;
    }
    const float inv = 1.0f / (float)max(count, 1);
    terms[center] = sum_ms * inv;
    terms[num_pixels + center] = sum_rp * inv;
    terms[2 * num_pixels + center] = sum_pc * inv;
  } else {
    const PlaneInSource* views = ProjectIntoSources(&pb, x, y, plane, plane_depth, 0, storage);
    for (int j = 0; j < NUM_SOURCES; ++j) {
      const float ms =
          SourceCost(&patch, x, y, plane, src_params, view_info, images, j, ViewOf(views, j));
      if (ms < COST_MAX) ++valid;
      c[j] = w_ms * ms + ExtraCost(&pb, x, y, plane_depth, ViewOf(views, j), j);
    }
    cost = InitCostAndViews(c, valid, &bits);
  }
  cost = PriorAdjustedCost(&pb, &patch, x, y, plane, cost);
  planes[center] = plane;
  costs[center] = cost;
  selected[center] = bits;
  evaluations[center] += (uint)(NUM_SOURCES * patch.matchable);
  sample_lanes[center] = (ushort)patch.lanes;
}

// The init cost and selected views of the current planes under the current weights from the
// C_ms,j InitHypotheses kept (keep_terms) for these planes and C_rp,j, C_pc,j computed again:
// the same operations on the same values as InitHypotheses with these weights, so the same
// bits, without a second NCC. Counts no evaluations.
__kernel void RescoreHypotheses(PROBLEM_ARGS, __global const float4* planes, __global float* costs,
                                __global uint* selected, __global const float* source_costs) {
  MAKE_PROBLEM(pb);
  const int x = get_global_id(0), y = get_global_id(1);
  if (x >= width || y >= height) return;
  const int center = y * width + x;
  const int num_pixels = width * height;
  const float4 plane = planes[center];
  const float plane_depth = PlaneDepthForTerms(&pb, x, y, plane);
  const float3 m = PlaneReferenceTerm(src_params, plane);
  float c[NUM_SOURCES];
  int valid = 0;
  for (int j = 0; j < NUM_SOURCES; ++j) {
    const float ms = source_costs[j * num_pixels + center];
    if (ms < COST_MAX) ++valid;
    // C_rp,j and C_pc,j as ExtraCost computes them (each only where its weight counts).
    const float rp = pb.geometric ? SourceGeometricCost(&pb, x, y, plane_depth, j) : 0.0f;
    float pc = 0.0f;
    if (pb.w_pc > 0.0f) {
      PlaneInSource view;
      ProjectPlaneInSource(src_params + j * SRC_PARAM_STRIDE, m, x, y, &view);
      pc = SourcePhotoConsistencyAt(&pb, x, y, view.centre, j);
    }
    c[j] = AggregatedFromTerms(&pb, ms, rp, pc);
  }
  uint bits;
  float cost = InitCostAndViews(c, valid, &bits);
#ifdef PLANAR_PRIOR
  RefPatch patch;  // PriorAdjustedCost asks whether the window is flat
  BuildRefPatch(images, view_info, boundaries, x, y, &patch);
  cost = PriorAdjustedCost(&pb, &patch, x, y, plane, cost);
#endif
  costs[center] = cost;
  selected[center] = bits;
}
