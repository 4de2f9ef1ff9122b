// refine.cl — plane refinement, chosen by -D (DESIGN §3.7, §3.10):
//  * default (`--refine acmmp`): five candidates around the current plane — (d_rand, n),
//    (d, n_rand), (d_rand, n_rand), (d, n_pert), (d_pert, n) with d_pert within +-2 % of d
//    (inside the depth range) and n_pert three random rotations of at most +-0.01 pi.
//  * REFINE_GIPUMA: 6 rounds of joint perturbation of depth and normal, the range halved every
//    round, starting from the full depth range and +-pi/2 on the normal.
//  * REFINE_SPHERICAL (SD-MVS): N_max = 3 rounds; round i rotates n about e1 by theta1 and the
//    result about e2 by theta2 (Rodrigues), theta ~ U[0, 5 deg 2^(N_max - i)]; the first round
//    (and any round after a rejected one) draws a random orthonormal pair perpendicular to n,
//    after an accepted round e1 <- normalize(n'' - n), e2 <- n'' x e1, so that the rotation
//    about e2 carries the normal further along the last successful move (e2 x n'' = e1) and
//    the one about e1 explores sideways; the paper prints e1 x n'', which would turn it back.
//    Depth: d' ~ U[min, max] of the current depths at the samples of the deformed patch of
//    level N_max - i (its level-i boundary distances, offsets scaled to level 0: coarse to
//    fine, so the interval narrows), read at pixels of the other colour only (they are not
//    written by this launch). Candidates (d', n), (d, n''), (d', n''). Normals facing away
//    from the camera are rejected.
//  * REFINE_NONE: no refinement.
// Every candidate is scored with the current view weights and kept if it is cheaper and its
// depth is inside the view's range.
//
// Defines: NUM_SOURCES; REFINE_GIPUMA | REFINE_SPHERICAL | REFINE_NONE (none = ACMMP).

#define REFINE_DEPTH_PERTURBATION 0.02f
#define SPHERICAL_ROUNDS 3
#define GIPUMA_ROUNDS 6

// `ray`: PixelRay at the pixel centre (x + 0.5, y + 0.5).
inline void TryCandidate(const Problem* pb, const RefPatch* patch, int x, int y, float3 ray,
                         float3 n, float depth, float4* plane, float* cost,
                         const float* weights, float weight_sum, uint* evals, bool* accepted) {
  if (!(Dot3(n, ray) < 0.0f)) return;  // faces away from the camera
  const float4 candidate = (float4)(n.x, n.y, n.z, PlaneDistanceOnRay(n, ray, depth));
  const float d = DepthOnRay(candidate, ray);
  if (!DepthInRange(pb, d)) return;
  const float c = WeightedCostBelow(pb, patch, x, y, candidate, weights, weight_sum, *cost, evals);
  if (c < *cost) {
    *plane = candidate;
    *cost = c;
    *accepted = true;
  }
}

inline void RefineAcmmp(const Problem* pb, const RefPatch* patch, int x, int y, float4* plane,
                        float* cost, const float* weights, float weight_sum, RandomStream* rng,
                        uint* evals) {
  const float u = (float)x + 0.5f, v = (float)y + 0.5f;
  const float3 ray = PixelRay(pb->K, u, v);
  const float3 n = (float3)((*plane).x, (*plane).y, (*plane).z);
  const float depth = DepthOnRay(*plane, ray);
  const float depth_rand = pb->depth_min + NextUniform(rng) * (pb->depth_max - pb->depth_min);
  const float3 n_rand = RandomNormal(rng, ray);
  const float lo = fmax((1.0f - REFINE_DEPTH_PERTURBATION) * depth, pb->depth_min);
  const float hi = fmin((1.0f + REFINE_DEPTH_PERTURBATION) * depth, pb->depth_max);
  const float depth_pert = lo < hi ? lo + NextUniform(rng) * (hi - lo) : depth;
  const float3 n_pert = PerturbNormal(rng, n, ray, REFINE_DEPTH_PERTURBATION * M_PI_F);

  const float depths[5] = {depth_rand, depth, depth_rand, depth, depth_pert};
  const float3 normals[5] = {n, n_rand, n_rand, n_pert, n};
  bool accepted = false;
  for (int i = 0; i < 5; ++i) {
    TryCandidate(pb, patch, x, y, ray, normals[i], depths[i], plane, cost, weights, weight_sum,
                 evals, &accepted);
  }
}

inline void RefineGipuma(const Problem* pb, const RefPatch* patch, int x, int y, float4* plane,
                         float* cost, const float* weights, float weight_sum, RandomStream* rng,
                         uint* evals) {
  const float u = (float)x + 0.5f, v = (float)y + 0.5f;
  const float3 ray = PixelRay(pb->K, u, v);
  float half_range = 0.5f * (pb->depth_max - pb->depth_min);
  float angle = 0.5f * M_PI_F;
  for (int round = 0; round < GIPUMA_ROUNDS; ++round) {
    const float3 n = (float3)((*plane).x, (*plane).y, (*plane).z);
    const float depth = DepthOnRay(*plane, ray);
    const float d = clamp(depth + (2.0f * NextUniform(rng) - 1.0f) * half_range, pb->depth_min,
                          pb->depth_max);
    const float3 np = PerturbNormal(rng, n, ray, 2.0f * angle);
    bool accepted = false;
    TryCandidate(pb, patch, x, y, ray, np, d, plane, cost, weights, weight_sum, evals, &accepted);
    half_range *= 0.5f;
    angle *= 0.5f;
  }
}

// [min, max] of the current depths at the samples of the level-`level` patch (deformed by the
// level's boundary distances, like the cost window of that level), its offsets scaled by
// 2^level to level-0 pixels, read at pixels of the other colour. Falls back to [d, d] when no
// sample is inside the image.
// Eight samples at a time: positions and DepthFromPlane's operations per lane as in the scalar
// form (correctly rounded divisions, no contraction), and fmin / fmax do not depend on the
// order, so the interval is the scalar one bit for bit (C++ twin:
// reference::PatchDepthInterval). perf put 6 % of a full-method photometric pass here, most
// of it the three divisions per sample.
inline float2 PatchDepthInterval(const Problem* pb, const RefPatch* patch,
                                 __global const float4* planes, int x, int y, int level,
                                 float depth) {
  float8 lo = (float8)(depth), hi = (float8)(depth);
  const float scale = (float)(1 << level);
  const float* ox = patch->ox[0];
  const float* oy = patch->oy[0];
  int count = patch->count[0];
  float level_ox[NUM_SAMPLES_PADDED], level_oy[NUM_SAMPLES_PADDED];
  if (level > 0) {
    uchar4 b = (uchar4)(0, 0, 0, 0);
#ifdef COST_PATCH_DEFORMED
    const int lw = max(1, pb->width >> level), lh = max(1, pb->height >> level);
    const int lx = min(x >> level, lw - 1), ly = min(y >> level, lh - 1);
    b = pb->boundaries[pb->view_info[VIEW_INFO_EXTRA + level] + ly * lw + lx];
#endif
    float dist[NUM_SAMPLES];
    count = WindowLayout(b, level_ox, level_oy, dist);
    for (int k = count; k < NUM_SAMPLES_PADDED; ++k) level_ox[k] = level_oy[k] = 0.0f;
    ox = level_ox;
    oy = level_oy;
  }
  const int8 lane = (int8)(0, 1, 2, 3, 4, 5, 6, 7);
  for (int base = 0; base < count; base += 8) {
    int8 xx = (int8)x + convert_int8(rint(vload8(0, ox + base) * scale));
    const int8 yy = (int8)y + convert_int8(rint(vload8(0, oy + base) * scale));
    const int8 own_colour = ((xx + yy) & 1) == ((x + y) & 1);
    xx += select((int8)0, select((int8)-1, (int8)1, xx + 1 < pb->width), own_colour);
    const int8 inside = lane + base < count & xx >= 0 & xx < pb->width & yy >= 0 & yy < pb->height;
    int index[8], use[8];
    vstore8(yy * pb->width + xx, 0, index);
    vstore8(inside, 0, use);
    float nx[8], ny[8], nz[8], nd[8];
    for (int l = 0; l < 8; ++l) {
      // Lanes outside the image or past the samples read a plane whose depth is rejected below.
      const float4 p = use[l] ? planes[index[l]] : (float4)(0.0f, 0.0f, 1.0f, 0.0f);
      nx[l] = p.x;
      ny[l] = p.y;
      nz[l] = p.z;
      nd[l] = p.w;
    }
    const float8 rx = (convert_float8(xx) + 0.5f - pb->K.z) / pb->K.x;
    const float8 ry = (convert_float8(yy) + 0.5f - pb->K.w) / pb->K.y;
    const float8 denom = vload8(0, nx) * rx + vload8(0, ny) * ry + vload8(0, nz) * 1.0f;
    const float8 d = -vload8(0, nd) / denom;
    const int8 keep = inside & d >= pb->depth_min & d <= pb->depth_max;
    lo = select(lo, fmin(lo, d), keep);
    hi = select(hi, fmax(hi, d), keep);
  }
  const float4 lo4 = fmin(lo.lo, lo.hi), hi4 = fmax(hi.lo, hi.hi);
  const float2 lo2 = fmin(lo4.lo, lo4.hi), hi2 = fmax(hi4.lo, hi4.hi);
  return (float2)(fmin(lo2.x, lo2.y), fmax(hi2.x, hi2.y));
}

// One spherical move (DESIGN §3.7): n rotated about e1 by theta1, the result about e2 by
// theta2, renormalised. C++ twin: reference::SphericalMove.
inline float3 SphericalMove(float3 n, float3 e1, float3 e2, float theta1, float theta2) {
  return Normalize3(RotateRodrigues(RotateRodrigues(n, e1, theta1), e2, theta2));
}

// The next round's directions after the move n -> n2 was accepted: e1 along the move, e2 =
// n2 x e1, so that rotating about e2 by a positive angle carries the normal further along e1.
// Returns false (and leaves e1, e2) when the move is too short to give a direction. C++ twin:
// reference::NextDirections.
inline bool NextDirections(float3 n, float3 n2, float3* e1, float3* e2) {
  const float3 move = n2 - n;
  const float len = sqrt(Dot3(move, move));
  if (!(len > 1e-6f)) return false;
  *e1 = move / len;
  *e2 = Normalize3(Cross3(n2, *e1));
  return true;
}

inline void RefineSpherical(const Problem* pb, const RefPatch* patch,
                            __global const float4* planes, int x, int y, float4* plane,
                            float* cost, const float* weights, float weight_sum,
                            RandomStream* rng, uint* evals) {
  const float3 ray = PixelRay(pb->K, (float)x + 0.5f, (float)y + 0.5f);
  float3 e1 = (float3)(0.0f, 0.0f, 0.0f), e2 = e1;
  bool follow = false;  // the previous round was accepted: descend along its move
  for (int round = 1; round <= SPHERICAL_ROUNDS; ++round) {
    const float3 n = (float3)((*plane).x, (*plane).y, (*plane).z);
    const float depth = DepthOnRay(*plane, ray);
    if (!follow) {
      e1 = RandomPerpendicular(rng, n);
      e2 = Cross3(n, e1);
    }
    const float max_angle = (5.0f * M_PI_F / 180.0f) * (float)(1 << (SPHERICAL_ROUNDS - round));
    const float theta1 = NextUniform(rng) * max_angle;
    const float theta2 = NextUniform(rng) * max_angle;
    const float3 n2 = SphericalMove(n, e1, e2, theta1, theta2);
    const float2 interval = PatchDepthInterval(pb, patch, planes, x, y, SPHERICAL_ROUNDS - round, depth);
    const float d = interval.x + NextUniform(rng) * (interval.y - interval.x);
    bool accepted = false, normal_moved = false;
    TryCandidate(pb, patch, x, y, ray, n, d, plane, cost, weights, weight_sum, evals, &accepted);
    bool step = false;
    TryCandidate(pb, patch, x, y, ray, n2, depth, plane, cost, weights, weight_sum, evals, &step);
    normal_moved |= step;
    step = false;
    TryCandidate(pb, patch, x, y, ray, n2, d, plane, cost, weights, weight_sum, evals, &step);
    normal_moved |= step;
    follow = normal_moved && NextDirections(n, n2, &e1, &e2);
  }
}
