// init.cl — hypothesis initialisation (DESIGN §3.10 "Init").
//
// What it computes, per pixel: a plane — from the previous pass's depth and normal where that
// depth is valid (geometric passes), else depth ~ U(depth_min, depth_max) and a uniform random
// normal facing the camera — and its initial cost: the mean of the best k = min(4, #valid)
// per-source aggregated costs C_ag,j (problem.cl);
// selected views = the sources at or below the k-th best cost.
//
// Defines: NUM_SOURCES, WINDOW_RADIUS, WINDOW_STEP, SIGMA_SPATIAL, SIGMA_COLOR.

#define INIT_TOP_K 4

__kernel void InitHypotheses(PROBLEM_ARGS, __global float4* planes, __global float* costs,
                             __global uint* selected, __global uint* evaluations,
                             __global const float* init_depth, __global const float* init_normal,
                             int use_init, uint rng_iteration, uint seed_lo, uint seed_hi,
                             uint view_id) {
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
  const PlaneInSource* views = ProjectIntoSources(&pb, x, y, plane, plane_depth, 0, storage);
  for (int j = 0; j < NUM_SOURCES; ++j) {
    const float ms =
        SourceCost(&patch, x, y, plane, src_params, view_info, images, j, ViewOf(views, j));
    if (ms < COST_MAX) ++valid;
    c[j] = w_ms * ms + ExtraCost(&pb, x, y, plane_depth, ViewOf(views, j), j);
  }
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
  cost = PriorAdjustedCost(&pb, &patch, x, y, plane, cost);
  uint bits = 0u;
  if (valid > 0) {
    for (int j = 0; j < NUM_SOURCES; ++j) {
      if (c[j] <= sorted[k - 1]) bits |= 1u << j;
    }
  }
  planes[center] = plane;
  costs[center] = cost;
  selected[center] = bits;
  evaluations[center] += (uint)(NUM_SOURCES * patch.matchable);
}
