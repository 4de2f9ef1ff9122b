// cost.cl — matching cost terms of DESIGN §3.3 (square and deformed patch, multi-scale C_ms)
// and §3.10 (geometric term).
//
// What it computes: the reference half of a bilateral-weighted NCC window at every pyramid
// level (sample offsets, values relative to the centre pixel, normalised bilateral weights,
// weighted mean and variance), built once per pixel; the source half for one plane hypothesis
// through its homography, giving per level clamp(1 - rho, 0, 2) and C_ms = the mean over the
// levels; and the forward-backward reprojection error into a source depth map, capped.
// C++ twins: src/mvs/reference/cost_reference.{h,cpp}.
//
// Square patch: side L = 2 WINDOW_RADIUS + 1, samples every WINDOW_STEP pixels (36 for 11/2).
// Deformed patch (COST_PATCH_DEFORMED): from the boundary distances (d_l, d_r, d_u, d_d) of
// the pixel at each level, L_h = 2L (d_l + d_r) / S and L_v = 2L (d_u + d_d) / S with
// S = d_l + d_r + d_u + d_d, each clipped to [DEFORMED_MIN_SIDE, 4L]; centre offset: the
// smallest shift that keeps the patch inside the instance (MinimalPatchShift), or with
// DEFORMED_OFFSET_PAPER the paper's ((d_r - d_l) / (d_l + d_r) L_h / 2, (d_d - d_u) / (d_u + d_d)
// L_v / 2) towards the interior; either clipped so the pixel stays inside the patch; n_h x n_v
// samples with n_h n_v <= the square patch's count and n_h / n_v ~ L_h / L_v, spread evenly
// over the patch; with DEFORM_ONLY_CROSSING only where the square window would leave the
// instance, elsewhere the square window. The spatial bilateral distance is taken from the
// patch centre with each axis scaled by L / L_h and L / L_v (a stretched patch weighs like the
// square one); the colour reference is the pixel itself. A square instance gives exactly the
// square patch.
//
// Pyramid: every view's levels are stored back to back (level 0, 1, 2: 4/3 of level 0); level l
// has floor(W / 2^l) x floor(H / 2^l) pixels and continuous coordinates u / 2^l. A level-l
// sample maps to level 0 by * 2^l, through the level-0 homography, and back by / 2^l.
//
// Defines: WINDOW_RADIUS, WINDOW_STEP (pixels), SIGMA_SPATIAL, SIGMA_COLOR (floats);
//          COST_SCALES (1..3); COST_PATCH_DEFORMED (optional) with DEFORMED_MIN_SIDE (pixels,
//          float, default 11 = L; DESIGN's 3 leaves slivers, see patch_match_options.h) and
//          DEFORMED_OFFSET_PAPER (optional: the paper's centre offset); DEFORM_ONLY_CROSSING
//          (optional: only pixels whose square window crosses the instance boundary,
//          i.e. min(d_l, d_r, d_u, d_d) < WINDOW_RADIUS, are deformed);
//          MIN_REF_VARIANCE (gray levels
//          squared, optional: reference windows flatter than this are not matched);
//          MULTISCALE_MAX_VARIANCE (gray levels squared, optional: a pixel whose level-0
//          window has at least this weighted variance uses level 0 alone, C_ms = c_0).

#define SAMPLES_PER_AXIS ((2 * WINDOW_RADIUS) / WINDOW_STEP + 1)
#define NUM_SAMPLES (SAMPLES_PER_AXIS * SAMPLES_PER_AXIS)
// The source half runs 8 samples at a time (float8), so PoCL emits wide code instead of a
// scalar loop; the sample arrays are padded to a multiple of 8 with zero-weight entries at
// offset 0 (the pixel itself, always a valid position), which add exactly 0 to every sum.
// The C++ twin (src/mvs/reference/cost_reference.cpp) keeps the same lanes, chunk order and
// HorizontalSum8 reduction, so both still compute the same bits.
#define SAMPLE_LANES 8
#define NUM_SAMPLES_PADDED (((NUM_SAMPLES + SAMPLE_LANES - 1) / SAMPLE_LANES) * SAMPLE_LANES)
#define MIN_VARIANCE 1e-5f
#ifndef MIN_REF_VARIANCE
#define MIN_REF_VARIANCE MIN_VARIANCE
#endif
#ifndef COST_SCALES
#define COST_SCALES 1
#endif
#ifndef DEFORMED_MIN_SIDE
#define DEFORMED_MIN_SIDE 11.0f
#endif

// View-table block of one view (the reference first, then the sources): per level l,
// [3l] width, [3l + 1] height, [3l + 2] offset of the level in the image buffer; then
// [9] offset of the view's depth map (sources) or of its boundary distances (reference).
#define VIEW_INFO_STRIDE 12
#define VIEW_INFO_EXTRA 9

typedef struct {
  float ox[COST_SCALES][NUM_SAMPLES_PADDED];      // sample offset from the pixel, level pixels
  float oy[COST_SCALES][NUM_SAMPLES_PADDED];
  // The sample positions in level-0 pixels, (u + ox) * 2^level with u the pixel centre at the
  // level: what BilateralNccCost puts through every hypothesis's homography, computed once
  // per pixel here instead of once per hypothesis and source (the same operations, so the
  // same bits as the C++ twin, which computes them in place).
  float sx[COST_SCALES][NUM_SAMPLES_PADDED];
  float sy[COST_SCALES][NUM_SAMPLES_PADDED];
  float value[COST_SCALES][NUM_SAMPLES_PADDED];   // I_r(sample) - I_r(pixel)
  float weight[COST_SCALES][NUM_SAMPLES_PADDED];  // bilateral weights normalised to sum 1
  int count[COST_SCALES];                  // samples used at the level
  float mean[COST_SCALES];                 // weighted mean of value
  float var[COST_SCALES];                  // weighted variance of value
  int scales;                              // levels averaged into C_ms at this pixel
  int matchable;  // 1 unless every level's var < MIN_REF_VARIANCE (then every cost is COST_MAX)
  // Sample lanes one evaluation (hypothesis x source) computes: per level that is sampled (not
  // flat), the window's count rounded up to the lanes BilateralNccCost runs (SampledLanes); 0
  // exactly when not matchable. What the benchmarks' flop count multiplies, instead of
  // assuming every level of every pixel.
  int lanes;
} RefPatch;

// Lanes BilateralNccCost computes for a level window of `count` samples: whole chunks of 8, a
// last chunk of at most 4 samples as 4 lanes.
inline int SampledLanes(int count) {
  const int chunks = (count + SAMPLE_LANES - 1) / SAMPLE_LANES;
  const bool half_tail = count - (chunks - 1) * SAMPLE_LANES <= SAMPLE_LANES / 2;
  return half_tail ? (chunks - 1) * SAMPLE_LANES + SAMPLE_LANES / 2 : chunks * SAMPLE_LANES;
}

// Centre offset along one axis of a patch whose samples reach `reach` pixels either side, for
// an instance that extends `neg` pixels before and `pos` pixels after the pixel: the smallest
// shift that keeps the patch inside the instance, or, when the instance is narrower than
// the patch, the shift that centres the patch on it; never so far that the pixel leaves it.
inline float MinimalPatchShift(float neg, float pos, float reach) {
  const float lo = reach - neg, hi = pos - reach;
  const float shift = lo <= hi ? clamp(0.0f, lo, hi) : 0.5f * (pos - neg);
  return clamp(shift, -reach, reach);
}

// Offsets and spatial distances of one level's window; returns the sample count.
inline int WindowLayout(uchar4 b, float* ox, float* oy, float* dist) {
  const float L = (float)(2 * WINDOW_RADIUS + 1);
  float Lh = L, Lv = L, cx = 0.0f, cy = 0.0f;
  int nh = SAMPLES_PER_AXIS, nv = SAMPLES_PER_AXIS;
#ifdef COST_PATCH_DEFORMED
  const float dl = b.x, dr = b.y, du = b.z, dd = b.w;
  const float sum = dl + dr + du + dd;
#ifdef DEFORM_ONLY_CROSSING
  // The paper deforms "the sample patch W intersecting with different instances": a pixel
  // whose square window lies inside its instance keeps the square window.
  const float nearest = min(min(dl, dr), min(du, dd));
  const bool deform = sum > 0.0f && nearest < (float)WINDOW_RADIUS;
#else
  const bool deform = sum > 0.0f;
#endif
  if (deform) {
    const float2 sides = DeformedSides(b, L, DEFORMED_MIN_SIDE);
    Lh = sides.x;
    Lv = sides.y;
    const float half_h = 0.5f * Lh - 0.5f, half_v = 0.5f * Lv - 0.5f;
#ifdef DEFORMED_OFFSET_PAPER
    if (dl + dr > 0.0f) cx = clamp((dr - dl) / (dl + dr) * 0.5f * Lh, -half_h, half_h);
    if (du + dd > 0.0f) cy = clamp((dd - du) / (du + dd) * 0.5f * Lv, -half_v, half_v);
#else
    cx = MinimalPatchShift(dl, dr, half_h);
    cy = MinimalPatchShift(du, dd, half_v);
#endif
    if (Lh != Lv) {
      nh = clamp((int)rint((float)SAMPLES_PER_AXIS * sqrt(Lh / Lv)), 1, NUM_SAMPLES);
      nv = max(1, min(NUM_SAMPLES / nh, NUM_SAMPLES));
    }
  }
#else
  (void)b;
#endif
  const float sh = nh > 1 ? (Lh - 1.0f) / (float)(nh - 1) : 0.0f;
  const float sv = nv > 1 ? (Lv - 1.0f) / (float)(nv - 1) : 0.0f;
  const float scale_h = L / Lh, scale_v = L / Lv;
  int k = 0;
  for (int j = 0; j < nv; ++j) {
    const float dy = ((float)j - 0.5f * (float)(nv - 1)) * sv;
    for (int i = 0; i < nh; ++i) {
      const float dx = ((float)i - 0.5f * (float)(nh - 1)) * sh;
      ox[k] = cx + dx;
      oy[k] = cy + dy;
      dist[k] = sqrt(dx * scale_h * dx * scale_h + dy * scale_v * dy * scale_v);
      ++k;
    }
  }
  return k;
}

// info: the reference's VIEW_INFO block; boundaries: the reference's boundary distances of all
// levels (offsets info[VIEW_INFO_EXTRA + l]); unused without COST_PATCH_DEFORMED.
inline void BuildRefPatch(__global const float* images, __global const int* info,
                          __global const uchar4* boundaries, int x, int y, RefPatch* patch) {
  const float spatial_scale = 1.0f / (2.0f * SIGMA_SPATIAL * SIGMA_SPATIAL);
  const float color_scale = 1.0f / (2.0f * SIGMA_COLOR * SIGMA_COLOR);
  patch->scales = COST_SCALES;
  for (int level = 0; level < COST_SCALES; ++level) {
    const int w = info[3 * level], h = info[3 * level + 1];
    __global const float* image = images + info[3 * level + 2];
    const float scale = 1.0f / (float)(1 << level);
    const float u = ((float)x + 0.5f) * scale, v = ((float)y + 0.5f) * scale;
    uchar4 b = (uchar4)(0, 0, 0, 0);
#ifdef COST_PATCH_DEFORMED
    const int lx = min(x >> level, w - 1), ly = min(y >> level, h - 1);
    b = boundaries[info[VIEW_INFO_EXTRA + level] + ly * w + lx];
#else
    (void)boundaries;
#endif
    float dist[NUM_SAMPLES];
    const int n = WindowLayout(b, patch->ox[level], patch->oy[level], dist);
    patch->count[level] = n;
    const float centre = SampleBilinear(image, w, h, u, v);
    // The bilateral exponents first, then their exp 8 at a time (PortableExp8, the same bits
    // as PortableExp per sample; the scalar chain was most of this function's time), then the
    // sum in sample order as before. Lanes past n are zeroed below.
    float arg[NUM_SAMPLES_PADDED];
    for (int k = 0; k < n; ++k) {
      const float val = SampleBilinear(image, w, h, u + patch->ox[level][k], v + patch->oy[level][k]) - centre;
      patch->value[level][k] = val;
      arg[k] = -dist[k] * spatial_scale - fabs(val) * color_scale;
    }
    for (int k = n; k < NUM_SAMPLES_PADDED; ++k) arg[k] = 0.0f;
    for (int c = 0; c < (n + SAMPLE_LANES - 1) / SAMPLE_LANES; ++c) {
      vstore8(PortableExp8(vload8(c, arg)), c, patch->weight[level]);
    }
    float sum_w = 0.0f;
    for (int k = 0; k < n; ++k) sum_w += patch->weight[level][k];
    const float inv = 1.0f / sum_w;
    float mean = 0.0f, sq = 0.0f;
    for (int k = 0; k < n; ++k) {
      patch->weight[level][k] *= inv;
      mean += patch->weight[level][k] * patch->value[level][k];
      sq += patch->weight[level][k] * patch->value[level][k] * patch->value[level][k];
    }
    for (int k = n; k < NUM_SAMPLES_PADDED; ++k) {
      patch->ox[level][k] = 0.0f;
      patch->oy[level][k] = 0.0f;
      patch->value[level][k] = 0.0f;
      patch->weight[level][k] = 0.0f;
    }
    const float up = (float)(1 << level);
    for (int k = 0; k < NUM_SAMPLES_PADDED; ++k) {
      patch->sx[level][k] = (u + patch->ox[level][k]) * up;
      patch->sy[level][k] = (v + patch->oy[level][k]) * up;
    }
    patch->mean[level] = mean;
    patch->var[level] = sq - mean * mean;
#ifdef MULTISCALE_MAX_VARIANCE
    // A window textured enough at level 0 is matched there alone: the coarse levels only
    // blur what the fine one already pins down.
    if (level == 0 && patch->var[0] >= MULTISCALE_MAX_VARIANCE) {
      patch->scales = 1;
      break;
    }
#endif
  }
  patch->matchable = 0;
  patch->lanes = 0;
  for (int level = 0; level < patch->scales; ++level) {
    const int sampled = !(patch->var[level] < MIN_REF_VARIANCE);
    patch->matchable |= sampled;
    if (sampled) patch->lanes += SampledLanes(patch->count[level]);
  }
}

// One plane hypothesis seen from one source: its level-0 homography and the reference pixel
// centre (x + 0.5, y + 0.5) through it, (u', v', w) as ApplyHomography returns it. The NCC at
// every level, C_pc and the cache hints all start from these, so they are computed once per
// (plane, source) instead of once per user (three homographies and up to four centre
// projections before; the same operations, so the same bits).
typedef struct {
  float h[9];
  float3 centre;
} PlaneInSource;

// `m`: the plane's PlaneReferenceTerm, the same for every source.
inline void ProjectPlaneInSource(__global const float* sp, float3 m, int x, int y,
                                 PlaneInSource* view) {
  HomographyFromReferenceTerm(sp, m, view->h);
  view->centre = ApplyHomography(view->h, (float)x + 0.5f, (float)y + 0.5f);
}

// Bilateral NCC cost at one level of the plane `view` (its level-0 homography and projected
// pixel centre), against the source level image `src` (src_width x src_height). COST_MAX when
// the pixel projects outside the source or behind it, or either window is (almost) flat.
inline float BilateralNccCost(const RefPatch* patch, int level, const PlaneInSource* view,
                              __global const float* src, int src_width, int src_height) {
  // A flat reference window costs COST_MAX whatever the source shows: decided before sampling
  // (the same value as testing it last; the temple's black background is ~20 % such pixels).
  if (patch->var[level] < MIN_REF_VARIANCE) return COST_MAX;
  const float down = 1.0f / (float)(1 << level);
  const float* h = view->h;
  const float3 c = view->centre;
  const float cu = c.x * down, cv = c.y * down;
  if (!(c.z > 0.0f) || !(cu >= 0.0f) || !(cu < (float)src_width) || !(cv >= 0.0f) ||
      !(cv < (float)src_height)) {
    return COST_MAX;
  }
  // Whole chunks of 8 samples, then the rest: a rest of at most 4 samples runs as float4 on
  // lanes 0..3 only. Lanes 4..7 of such a chunk are zero-weight padding, which would add exactly
  // +-0 to sums that are never -0, so skipping them gives the same bits (the C++ twin still
  // computes them).
  const int count = patch->count[level];
  const int chunks = (count + SAMPLE_LANES - 1) / SAMPLE_LANES;
  const bool half_tail = count - (chunks - 1) * SAMPLE_LANES <= SAMPLE_LANES / 2;
  const int full_chunks = half_tail ? chunks - 1 : chunks;
  // The first two rows of h with the bilinear lookup's half-pixel shift folded in:
  // (row0 - 2^level / 2 row2) . p * iw = row0 . p * iw - 0.5 with iw = 2^-level / (row2 . p), so
  // the loop yields corner-relative level coordinates (SampleCorner8) directly. Products and sums
  // of the loop are fused multiply-adds (exact rounding, as the twin's std::fma).
  const float half_up = 0.5f * (float)(1 << level);
  const float g0 = h[0] - half_up * h[6], g1 = h[1] - half_up * h[7], g2 = h[2] - half_up * h[8];
  const float g3 = h[3] - half_up * h[6], g4 = h[4] - half_up * h[7], g5 = h[5] - half_up * h[8];
  float8 sum_mean = (float8)(0.0f), sum_sq = (float8)(0.0f), sum_cross = (float8)(0.0f);
  float shift = 0.0f;
  for (int c = 0; c < full_chunks; ++c) {
    const float8 pu = vload8(c, patch->sx[level]);
    const float8 pv = vload8(c, patch->sy[level]);
    const float8 iw = down / fma(h[6], pu, fma(h[7], pv, h[8]));
    float8 s = SampleCorner8(src, src_width, src_height, fma(g0, pu, fma(g1, pv, g2)) * iw,
                             fma(g3, pu, fma(g4, pv, g5)) * iw);
    if (c == 0) shift = s.s0;  // shifting by a constant keeps the float sums well conditioned
    s -= shift;
    const float8 w = vload8(c, patch->weight[level]);
    const float8 ws = w * s;
    sum_mean += ws;
    sum_sq = fma(ws, s, sum_sq);
    sum_cross = fma(ws, vload8(c, patch->value[level]), sum_cross);
  }
  if (half_tail) {
    const int c = chunks - 1;
    const float4 pu = vload4(2 * c, patch->sx[level]);
    const float4 pv = vload4(2 * c, patch->sy[level]);
    const float4 iw = down / fma(h[6], pu, fma(h[7], pv, h[8]));
    float4 s = SampleCorner4(src, src_width, src_height, fma(g0, pu, fma(g1, pv, g2)) * iw,
                             fma(g3, pu, fma(g4, pv, g5)) * iw);
    if (c == 0) shift = s.s0;
    s -= shift;
    const float4 w = vload4(2 * c, patch->weight[level]);
    const float4 ws = w * s;
    sum_mean.lo += ws;
    sum_sq.lo = fma(ws, s, sum_sq.lo);
    sum_cross.lo = fma(ws, vload4(2 * c, patch->value[level]), sum_cross.lo);
  }
  const float mean = HorizontalSum8(sum_mean), sq = HorizontalSum8(sum_sq),
              cross = HorizontalSum8(sum_cross);
  const float var = sq - mean * mean;
  if (var < MIN_VARIANCE) return COST_MAX;
  const float cov = cross - mean * patch->mean[level];
  const float ncc = cov / sqrt(patch->var[level] * var);
  return clamp(1.0f - ncc, 0.0f, COST_MAX);
}

// Photometric cost C_ms of `plane` at (x, y) against source j: the mean over the pixel's
// levels (patch->scales). `view`: the plane already projected into j (ProjectPlaneInSource),
// or 0 to project it here; only a matchable pixel needs it (an unmatchable one costs COST_MAX
// at every level before anything is projected).
// view_info holds the reference's block first, then source j's at j + 1.
inline float SourceCost(const RefPatch* patch, int x, int y, float4 plane,
                        __global const float* src_params, __global const int* view_info,
                        __global const float* images, int j, const PlaneInSource* view) {
  PlaneInSource own;
  if (!view && patch->matchable) {
    __global const float* sp = src_params + j * SRC_PARAM_STRIDE;
    ProjectPlaneInSource(sp, PlaneReferenceTerm(sp, plane), x, y, &own);
    view = &own;
  }
  __global const int* si = view_info + (j + 1) * VIEW_INFO_STRIDE;
  float sum = 0.0f;
  for (int level = 0; level < patch->scales; ++level) {
    sum += BilateralNccCost(patch, level, view, images + si[3 * level + 2], si[3 * level],
                            si[3 * level + 1]);
  }
  return sum * (1.0f / (float)patch->scales);
}

// Forward-backward reprojection error (pixels) of the plane point at (x, y) through source j's
// depth map, capped at max_cost; an invalid (0) or missing source depth gives max_cost.
// Forward, K_s X_s = B (u, v, 1) depth + k; back, K_r X_r = C (u_s, v_s, 1) d_s - e (the
// source's packed matrices, in double on the host): one division per projection instead of
// the chain through camera coordinates (eight). The third coordinates are X_s.z and X_r.z, so
// "in front of the camera" is tested on them. Products and sums are fused multiply-adds (the
// C++ twin uses std::fma).
// The reference pixel (u, v) at `depth` in source pixels: (u_s, v_s, X_s.z) from
// K_s X_s = B (u, v, 1) depth + k; u_s and v_s are not finite when X_s.z is 0. Shared by
// GeometricCost and its cache hint (problem.cl).
inline float3 ProjectToSource(__global const float* sp, float u, float v, float depth) {
  const float qz = fma(fma(sp[6], u, fma(sp[7], v, sp[8])), depth, sp[11]);
  const float iq = 1.0f / qz;
  return (float3)(fma(fma(sp[0], u, fma(sp[1], v, sp[2])), depth, sp[9]) * iq,
                  fma(fma(sp[3], u, fma(sp[4], v, sp[5])), depth, sp[10]) * iq, qz);
}

// GeometricCost of a plane whose depth at the pixel centre (u, v) is `depth` (DepthFromPlane):
// the depth is the same for every source, so the callers that score one plane against all of
// them compute it once.
inline float GeometricCostAtDepth(float u, float v, float depth, __global const float* sp,
                                  __global const float* src_depth, int src_width,
                                  int src_height, float max_cost) {
  if (!(depth > 0.0f)) return max_cost;
  const float3 q = ProjectToSource(sp, u, v, depth);
  if (!(q.z > 0.0f)) return max_cost;
  const float us = q.x, vs = q.y;
  if (!(us >= 0.0f) || !(us < (float)src_width) || !(vs >= 0.0f) || !(vs < (float)src_height)) {
    return max_cost;
  }
  const float ds = src_depth[(int)vs * src_width + (int)us];
  if (!(ds > 0.0f)) return max_cost;
  const float wz = fma(fma(sp[22], us, fma(sp[23], vs, sp[24])), ds, -sp[27]);
  if (!(wz > 0.0f)) return max_cost;
  const float iw = 1.0f / wz;
  const float ub = fma(fma(sp[16], us, fma(sp[17], vs, sp[18])), ds, -sp[25]) * iw;
  const float vb = fma(fma(sp[19], us, fma(sp[20], vs, sp[21])), ds, -sp[26]) * iw;
  const float err = sqrt((u - ub) * (u - ub) + (v - vb) * (v - vb));
  return fmin(err, max_cost);
}

inline float GeometricCost(float4 Kr, int x, int y, float4 plane, __global const float* sp,
                           __global const float* src_depth, int src_width, int src_height,
                           float max_cost) {
  const float u = (float)x + 0.5f, v = (float)y + 0.5f;
  return GeometricCostAtDepth(u, v, DepthFromPlane(Kr, plane, u, v), sp, src_depth, src_width,
                              src_height, max_cost);
}
