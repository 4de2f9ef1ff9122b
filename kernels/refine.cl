// refine.cl — ACMMP's plane refinement (DESIGN §3.10, `--refine acmmp`).
//
// What it computes: five candidates around the current plane — (d_rand, n), (d, n_rand),
// (d_rand, n_rand), (d, n_pert), (d_pert, n) with d_pert within +-2 % of d (inside the depth
// range) and n_pert three random rotations of at most +-0.01 pi — each scored with the current
// view weights; the cheapest one that improves the cost and stays in range is kept.
//
// Defines: NUM_SOURCES.

#define REFINE_DEPTH_PERTURBATION 0.02f

inline void RefineAcmmp(const Problem* pb, const RefPatch* patch, int x, int y, float4* plane,
                        float* cost, const float* weights, float weight_sum, RandomStream* rng,
                        uint* evals) {
  const float u = (float)x + 0.5f, v = (float)y + 0.5f;
  const float3 ray = PixelRay(pb->K, u, v);
  const float3 n = (float3)((*plane).x, (*plane).y, (*plane).z);
  const float depth = DepthFromPlane(pb->K, *plane, u, v);
  const float depth_rand = pb->depth_min + NextUniform(rng) * (pb->depth_max - pb->depth_min);
  const float3 n_rand = RandomNormal(rng, ray);
  const float lo = fmax((1.0f - REFINE_DEPTH_PERTURBATION) * depth, pb->depth_min);
  const float hi = fmin((1.0f + REFINE_DEPTH_PERTURBATION) * depth, pb->depth_max);
  const float depth_pert = lo < hi ? lo + NextUniform(rng) * (hi - lo) : depth;
  const float3 n_pert = PerturbNormal(rng, n, ray, REFINE_DEPTH_PERTURBATION * M_PI_F);

  const float depths[5] = {depth_rand, depth, depth_rand, depth, depth_pert};
  const float3 normals[5] = {n, n_rand, n_rand, n_pert, n};
  for (int i = 0; i < 5; ++i) {
    const float3 ni = normals[i];
    const float4 candidate = (float4)(ni.x, ni.y, ni.z, PlaneDistance(pb->K, ni, u, v, depths[i]));
    const float c = WeightedCost(pb, patch, x, y, candidate, weights, weight_sum, evals);
    const float d = DepthFromPlane(pb->K, candidate, u, v);
    if (DepthInRange(pb, d) && c < *cost) {
      *plane = candidate;
      *cost = c;
    }
  }
}
