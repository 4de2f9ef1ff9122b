// sampling_ceiling.cl — how fast a device can run the matching cost's inner loop at all
// (bench_sampling: the cost kernels' share of the device peak), measured on a synthetic workload
// free of everything else CheckerboardUpdate does (propagation, view selection, refinement).
//
// What it computes: for every pixel (x, y) of a random-texture image, the sum over
// NUM_HYPOTHESES x NUM_WARPS evaluations of the square window's NCC cost (11 x 11 every other
// pixel: 36 samples, uniform weights, bilinear samples through a per-evaluation homography
// that depends on the pixel, the hypothesis and the warp). It is the work of one
// hypothesis x source of BilateralNccCost without the bilateral weights: the same projection,
// sampler and sums per sample. C++ twin: bench/sampling/sampling_ceiling_reference.cpp
// (SamplingCeilingCost, in double).
//
// Five layouts of the same loop, all but the last giving the same sample values:
//  * SamplingPerPixel: one work-item per pixel, 8 samples at a time through SampleCorner8
//    (common.cl), the layout and sampler of cost.cl today.
//  * SamplingPerPixelQuads: the same, each sample's 2 x 2 neighbourhood read as one float4 of
//    a "quad" image (texel i holds image[i], [i + 1], [i + width], [i + width + 1]: 4x the
//    memory).
//  * SamplingAcrossPixels: one work-item per 16 consecutive pixels of a row, one float16 lane
//    per pixel, samples in sequence; each lane's bilinear pairs come from two 64-bit gathers
//    per row (the wide layout a redesign would use).
//  * SamplingAcrossQuads: that layout reading the quad image, one float4 per lane and sample.
//  * SamplingContiguous: SamplingAcrossPixels with the gathers replaced by contiguous loads
//    at lane 0's address. Its values are NOT the NCC: it is the same arithmetic with the
//    memory access taken out, i.e. the rate the loop would run at if sampling were free.
//
// Defines: none (the constants below mirror the square window of cost.cl).
// Launch: the per-pixel kernels global (width, height), the others (width / 16, height).
// `origin` is the image position of output pixel (0, 0); the image must extend at least
// kSamplingMargin pixels around the output region, plus 32 padding floats at its end; `quads`
// has one float4 per image pixel.

#define SAMPLING_RADIUS 5
#define SAMPLING_STEP 2
#define SAMPLING_COUNT 36         // (2 * 5 / 2 + 1)^2
#define SAMPLING_PADDED 40        // a multiple of 8; padding lanes have weight 0 at offset 0
#define SAMPLING_INV_COUNT (1.0f / 36.0f)

// The homography of evaluation (hypothesis h, warp s) at pixel x, y (image coordinates):
// a mild perspective warp and a shift of a few pixels, different for every evaluation.
#define SAMPLING_HOMOGRAPHY(T, x, y, h, s)                                                  \
  const float alpha = 0.002f * (float)((h) + 1), beta = 0.003f * (float)((s) + 1);          \
  const T h0 = (T)(1.0f + alpha) + (x) * 1e-7f, h1 = (T)(beta);                             \
  const T h2 = (T)(3.0f + (float)(s)) + (x) * 1e-4f, h3 = (T)(-beta);                       \
  const T h4 = (T)(1.0f - alpha), h5 = (T)(2.0f + 0.5f * (float)(h)) + (y) * 1e-4f;         \
  const T h6 = (T)(1e-5f * (float)((s) + 1)) + (x) * 1e-9f, h7 = (T)(2e-5f * (float)((h) + 1)); \
  const T h8 = (T)(1.0f);                                                                   \
  /* the bilinear lookup's half-pixel shift folded in, as in cost.cl */                     \
  const T g0 = h0 - 0.5f * h6, g1 = h1 - 0.5f * h7, g2 = h2 - 0.5f * h8;                          \
  const T g3 = h3 - 0.5f * h6, g4 = h4 - 0.5f * h7, g5 = h5 - 0.5f * h8;

// SampleCorner8 (common.cl) reading the quad image: the same clamping and weights, each lane's
// four corners from one float4, split into corners by two rounds of even/odd shuffles.
inline float8 SampleQuad8(__global const float4* quads, int width, int height, float8 qx,
                          float8 qy) {
  float8 ax, ay;
  const int8 i = CornerTexels8(width, height, qx, qy, &ax, &ay);
  const float16 lo = (float16)(quads[i.s0], quads[i.s1], quads[i.s2], quads[i.s3]);
  const float16 hi = (float16)(quads[i.s4], quads[i.s5], quads[i.s6], quads[i.s7]);
  const float8 ac_lo = lo.even, bd_lo = lo.odd, ac_hi = hi.even, bd_hi = hi.odd;
  const float8 a = (float8)(ac_lo.even, ac_hi.even), c = (float8)(ac_lo.odd, ac_hi.odd);
  const float8 b = (float8)(bd_lo.even, bd_hi.even), d = (float8)(bd_lo.odd, bd_hi.odd);
  return BilinearFromCorners8(ax, ay, a, b, c, d);
}

// The per-pixel body; SAMPLE(qx, qy) is the float8 bilinear sampler.
#define SAMPLING_PER_PIXEL_BODY(SAMPLE)                                                       \
  const int ox = get_global_id(0), oy = get_global_id(1);                                   \
  const int x = origin.x + ox, y = origin.y + oy;                                           \
  float sx[SAMPLING_PADDED], sy[SAMPLING_PADDED], value[SAMPLING_PADDED], weight[SAMPLING_PADDED]; \
  const float centre = image[y * width + x];                                                \
  float mean_r = 0.0f, sq_r = 0.0f;                                                         \
  int k = 0;                                                                                \
  for (int j = -SAMPLING_RADIUS; j <= SAMPLING_RADIUS; j += SAMPLING_STEP) {                \
    for (int i = -SAMPLING_RADIUS; i <= SAMPLING_RADIUS; i += SAMPLING_STEP) {              \
      sx[k] = (float)(x + i) + 0.5f;                                                        \
      sy[k] = (float)(y + j) + 0.5f;                                                        \
      value[k] = image[(y + j) * width + x + i] - centre;                                   \
      weight[k] = SAMPLING_INV_COUNT;                                                       \
      mean_r += weight[k] * value[k];                                                       \
      sq_r += weight[k] * value[k] * value[k];                                              \
      ++k;                                                                                  \
    }                                                                                       \
  }                                                                                         \
  for (; k < SAMPLING_PADDED; ++k) {                                                        \
    sx[k] = (float)x + 0.5f;                                                                \
    sy[k] = (float)y + 0.5f;                                                                \
    value[k] = 0.0f;                                                                        \
    weight[k] = 0.0f;                                                                       \
  }                                                                                         \
  const float var_r = sq_r - mean_r * mean_r;                                               \
  const float fx = (float)x, fy = (float)y;                                                 \
  float total = 0.0f;                                                                       \
  for (int hyp = 0; hyp < num_hypotheses; ++hyp) {                                          \
    for (int s = 0; s < num_warps; ++s) {                                                   \
      SAMPLING_HOMOGRAPHY(float, fx, fy, hyp, s)                                            \
      float8 sum_mean = (float8)(0.0f), sum_sq = (float8)(0.0f), sum_cross = (float8)(0.0f); \
      float shift = 0.0f;                                                                   \
      for (int c = 0; c < SAMPLING_PADDED / 8; ++c) {                                       \
        const float8 pu = vload8(c, sx), pv = vload8(c, sy);                                \
        const float8 iw = 1.0f / fma(h6, pu, fma(h7, pv, h8));                              \
        float8 v = SAMPLE(fma(g0, pu, fma(g1, pv, g2)) * iw, fma(g3, pu, fma(g4, pv, g5)) * iw); \
        if (c == 0) shift = v.s0;                                                           \
        v -= shift;                                                                         \
        const float8 ws = vload8(c, weight) * v;                                            \
        sum_mean += ws;                                                                     \
        sum_sq = fma(ws, v, sum_sq);                                                        \
        sum_cross = fma(ws, vload8(c, value), sum_cross);                                   \
      }                                                                                     \
      const float m = HorizontalSum8(sum_mean), q = HorizontalSum8(sum_sq),                 \
                  cross = HorizontalSum8(sum_cross);                                        \
      const float ncc = (cross - m * mean_r) / sqrt(var_r * (q - m * m) + 1e-12f);          \
      total += clamp(1.0f - ncc, 0.0f, COST_MAX);                                           \
    }                                                                                       \
  }                                                                                         \
  out[oy * get_global_size(0) + ox] = total;

#define SAMPLE_PAIRS(qx, qy) SampleCorner8(image, width, height, qx, qy)
#define SAMPLE_QUADS(qx, qy) SampleQuad8(quads, width, height, qx, qy)

#define SAMPLING_ARGS                                                                         \
  __global const float *image, __global const float4 *quads, int width, int height,         \
      int2 origin, int num_hypotheses, int num_warps, __global float *out

__kernel void SamplingPerPixel(SAMPLING_ARGS) { SAMPLING_PER_PIXEL_BODY(SAMPLE_PAIRS) }

__kernel void SamplingPerPixelQuads(SAMPLING_ARGS) { SAMPLING_PER_PIXEL_BODY(SAMPLE_QUADS) }

// The pairs (image[i], image[i + 1]) of 8 lanes as one 64-bit load each (LLVM makes one
// 64-bit gather of them); the result's even lanes are the left, odd lanes the right values.
inline float16 GatherPairs8(__global const float* image, int8 i) {
  return (float16)(vload2(0, image + i.s0), vload2(0, image + i.s1), vload2(0, image + i.s2),
                   vload2(0, image + i.s3), vload2(0, image + i.s4), vload2(0, image + i.s5),
                   vload2(0, image + i.s6), vload2(0, image + i.s7));
}

// The 16-lane body; LOAD_CORNERS(index, a, b, c, d) fetches each lane's corners
// image[index], [index + 1], [index + width], [index + width + 1].
#define SAMPLING_ACROSS_BODY(LOAD_CORNERS)                                                   \
  const int ox = get_global_id(0) * 16, oy = get_global_id(1);                              \
  const int x = origin.x + ox, y = origin.y + oy;                                           \
  const int16 lane = (int16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);           \
  const int16 xi = (int16)(x) + lane;                                                       \
  const float16 fx = convert_float16(xi), fy = (float16)((float)y);                        \
  const float16 centre = vload16(0, image + y * width + x);                                 \
  float16 value[SAMPLING_COUNT];                                                            \
  float16 mean_r = (float16)(0.0f), sq_r = (float16)(0.0f);                                 \
  int k = 0;                                                                                \
  for (int j = -SAMPLING_RADIUS; j <= SAMPLING_RADIUS; j += SAMPLING_STEP) {                \
    for (int i = -SAMPLING_RADIUS; i <= SAMPLING_RADIUS; i += SAMPLING_STEP) {              \
      value[k] = vload16(0, image + (y + j) * width + x + i) - centre;                      \
      mean_r += SAMPLING_INV_COUNT * value[k];                                              \
      sq_r += SAMPLING_INV_COUNT * value[k] * value[k];                                     \
      ++k;                                                                                  \
    }                                                                                       \
  }                                                                                         \
  const float16 var_r = sq_r - mean_r * mean_r;                                             \
  const float16 hi_x = (float16)((float)(width - 1)), hi_y = (float16)((float)(height - 1)); \
  float16 total = (float16)(0.0f);                                                          \
  for (int hyp = 0; hyp < num_hypotheses; ++hyp) {                                          \
    for (int s = 0; s < num_warps; ++s) {                                                   \
      SAMPLING_HOMOGRAPHY(float16, fx, fy, hyp, s)                                          \
      float16 sum_mean = (float16)(0.0f), sum_sq = (float16)(0.0f);                         \
      float16 sum_cross = (float16)(0.0f), shift = (float16)(0.0f);                         \
      int k = 0;                                                                            \
      for (int j = -SAMPLING_RADIUS; j <= SAMPLING_RADIUS; j += SAMPLING_STEP) {            \
        for (int i = -SAMPLING_RADIUS; i <= SAMPLING_RADIUS; i += SAMPLING_STEP) {          \
          const float16 pu = fx + ((float)i + 0.5f), pv = fy + ((float)j + 0.5f);           \
          const float16 iw = 1.0f / fma(h6, pu, fma(h7, pv, h8));                          \
          const float16 px = clamp(fma(g0, pu, fma(g1, pv, g2)) * iw, (float16)(0.0f), hi_x); \
          const float16 py = clamp(fma(g3, pu, fma(g4, pv, g5)) * iw, (float16)(0.0f), hi_y); \
          const int16 x0 = min(convert_int16(px), (int16)(width - 2));                      \
          const int16 y0 = min(convert_int16(py), (int16)(height - 2));                     \
          const float16 ax = px - convert_float16(x0), ay = py - convert_float16(y0);       \
          const int16 index = y0 * width + x0;                                              \
          float16 a, b, c, d;                                                               \
          LOAD_CORNERS(index, a, b, c, d)                                                   \
          const float16 top = fma(ax, b - a, a), bottom = fma(ax, d - c, c);                \
          float16 v = fma(ay, bottom - top, top);                                           \
          if (k == 0) shift = v;                                                            \
          v -= shift;                                                                       \
          const float16 ws = SAMPLING_INV_COUNT * v;                                        \
          sum_mean += ws;                                                                   \
          sum_sq = fma(ws, v, sum_sq);                                                      \
          sum_cross = fma(ws, value[k], sum_cross);                                         \
          ++k;                                                                              \
        }                                                                                   \
      }                                                                                     \
      const float16 ncc =                                                                   \
          (sum_cross - sum_mean * mean_r) / sqrt(var_r * (sum_sq - sum_mean * sum_mean) + 1e-12f); \
      total += clamp(1.0f - ncc, (float16)(0.0f), (float16)(COST_MAX));                    \
    }                                                                                       \
  }                                                                                         \
  vstore16(total, 0, out + oy * get_global_size(0) * 16 + ox);

// Pair-interleaved rows (even lanes left, odd lanes right) to corners.
#define PAIRS_TO_CORNERS(t_lo, t_hi, b_lo, b_hi, a, b, c, d)                                 \
  a = (float16)(t_lo.even, t_hi.even);                                                      \
  b = (float16)(t_lo.odd, t_hi.odd);                                                        \
  c = (float16)(b_lo.even, b_hi.even);                                                      \
  d = (float16)(b_lo.odd, b_hi.odd);

#define LOAD_GATHERED(index, a, b, c, d)                                                     \
  {                                                                                         \
    const float16 t_lo = GatherPairs8(image, index.lo), t_hi = GatherPairs8(image, index.hi); \
    const float16 b_lo = GatherPairs8(image, index.lo + width);                             \
    const float16 b_hi = GatherPairs8(image, index.hi + width);                             \
    PAIRS_TO_CORNERS(t_lo, t_hi, b_lo, b_hi, a, b, c, d)                                    \
  }

// 16 quads as 4 float16 of (a, b, c, d) per lane, then even/odd twice to corners.
#define LOAD_QUADS(index, a, b, c, d)                                                        \
  {                                                                                         \
    const float16 l0 = (float16)(quads[index.s0], quads[index.s1], quads[index.s2], quads[index.s3]); \
    const float16 l1 = (float16)(quads[index.s4], quads[index.s5], quads[index.s6], quads[index.s7]); \
    const float16 l2 = (float16)(quads[index.s8], quads[index.s9], quads[index.sa], quads[index.sb]); \
    const float16 l3 = (float16)(quads[index.sc], quads[index.sd], quads[index.se], quads[index.sf]); \
    const float8 e0 = l0.even, o0 = l0.odd, e1 = l1.even, o1 = l1.odd;                      \
    const float8 e2 = l2.even, o2 = l2.odd, e3 = l3.even, o3 = l3.odd;                      \
    a = (float16)(e0.even, e1.even, e2.even, e3.even);                                      \
    c = (float16)(e0.odd, e1.odd, e2.odd, e3.odd);                                          \
    b = (float16)(o0.even, o1.even, o2.even, o3.even);                                      \
    d = (float16)(o0.odd, o1.odd, o2.odd, o3.odd);                                          \
  }

#define LOAD_CONTIGUOUS(index, a, b, c, d)                                                   \
  {                                                                                         \
    const float16 t_lo = vload16(0, image + index.s0), t_hi = vload16(0, image + index.s0 + 16); \
    const float16 b_lo = vload16(0, image + index.s0 + width);                              \
    const float16 b_hi = vload16(0, image + index.s0 + width + 16);                         \
    PAIRS_TO_CORNERS(t_lo, t_hi, b_lo, b_hi, a, b, c, d)                                    \
  }

__kernel void SamplingAcrossPixels(SAMPLING_ARGS) { SAMPLING_ACROSS_BODY(LOAD_GATHERED) }

__kernel void SamplingAcrossQuads(SAMPLING_ARGS) { SAMPLING_ACROSS_BODY(LOAD_QUADS) }

__kernel void SamplingContiguous(SAMPLING_ARGS) { SAMPLING_ACROSS_BODY(LOAD_CONTIGUOUS) }
