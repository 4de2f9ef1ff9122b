// common.cl — building blocks shared by every PatchMatch kernel (OpenCL C 1.2).
//
// What it computes: Philox4x32-10 counter-based random numbers keyed by (seed, view, pixel,
// iteration, purpose); pinhole projection helpers; plane <-> depth conversion; plane-induced
// homographies from the reference to a source; bilinear sampling clamped to the image edge;
// uniform random normals (Marsaglia) facing the camera. Each function has a scalar C++ twin in
// src/mvs/reference/ with the same name and argument order.
//
// Conventions (DESIGN §3): pixel (x, y) has its centre at continuous (x + 0.5, y + 0.5); a
// plane is float4 (n.x, n.y, n.z, d) in the reference camera frame with d = -n.X; images are
// float gray 0..255, row-major, stored back to back in one buffer.
//
// Defines: none required here.

// No contraction of a * b + c into one fused multiply-add: every device (and the C++ twins, built
// with -ffp-contract=off) rounds each product and sum on its own. Together with the portable
// math below and correctly rounded division and sqrt, PoCL computes the same bits as the twins
// (tests/xdev). With contraction and the builtin exp/sin/cos, PoCL and the twins drifted apart
// through PatchMatch's argmins (temple at 160 px: 94 % of the pixels within 0.5 % relative
// depth; the same device with contraction on vs off: 89 %). CPU time on PoCL unchanged within
// the noise (bench_depth 320x240, 5 sources: 4.45 vs 4.46 s).
#pragma OPENCL FP_CONTRACT OFF

#define COST_MAX 2.0f

// Small per-(plane, source) helpers that PoCL's inliner leaves as calls are forced inline:
// without it (temple view 6, runs alternating) the default method's photometric pass takes
// 3.58 s instead of 3.42 s and the full method's geometric passes 4.46 + 4.29 s instead of
// 4.28 + 4.12 s. Inlining changes no value. Forcing the larger projection helpers
// too made the full method 8 % slower, so only the small ones carry it.
#if defined(__has_attribute)
#if __has_attribute(always_inline)
#define FORCE_INLINE inline __attribute__((always_inline))
#endif
#endif
#ifndef FORCE_INLINE
#define FORCE_INLINE inline
#endif

// ---------------------------------------------------------------------------------------------
// Portable math: exp, sin/cos and the vector helpers from IEEE-754 +, -, *, /, sqrt and rint
// only, so that (with no contraction and correctly rounded division and sqrt, see
// PatchMatchProgramOptions) every device and the C++ twins (src/mvs/reference/math_reference.h)
// compute the same bits; the builtins differ by a few ulps between PoCL, GPUs and libm, and
// PatchMatch's argmins turn a few ulps into other winners.

// e^r for |r| <= ln2 / 2: Horner's form of the Taylor series to r^7 (1/7!, 1/6!, ..., 1, 1), for
// a float or a floatN r; one expression for PortableExp and PortableExp8, the same operations
// in the same order as the twin's.
#define EXP_TAYLOR7(r)                                                                        \
  (((((((1.98412701e-04f * (r) + 1.38888892e-03f) * (r) + 8.33333377e-03f) * (r) +            \
       4.16666679e-02f) * (r) + 1.66666672e-01f) * (r) + 0.5f) * (r) + 1.0f) * (r) + 1.0f)

// e^x to ~2 ulps: x = n ln2 + r with |r| <= ln2 / 2 (ln2 split so that n * hi is exact), e^r by
// its Taylor series to r^7 (remainder < 6e-9 relative), times 2^n from the exponent bits.
// Below -86 the result is 0 (no subnormals: devices may flush them), NaN stays NaN.
inline float PortableExp(float x) {
  if (!(x >= -86.0f)) return x < -86.0f ? 0.0f : x;
  if (x > 88.0f) return INFINITY;
  const float n = rint(x * 1.44269502f);
  const float r = (x - n * 0.693115234375f) - n * 3.19461833e-05f;
  return EXP_TAYLOR7(r) * as_float(((int)n + 127) << 23);
}

// PortableExp on 8 lanes: the same operations lane by lane, so the same bits as 8 scalar calls;
// the out-of-range lanes are selected at the end (their polynomial runs on a clamped x).
inline float8 PortableExp8(float8 x) {
  const float8 xc = clamp(x, -86.0f, 88.0f);  // NaN lanes become something finite here
  const float8 n = rint(xc * 1.44269502f);
  const float8 r = (xc - n * 0.693115234375f) - n * 3.19461833e-05f;
  float8 e = EXP_TAYLOR7(r) * as_float8((convert_int8(n) + 127) << 23);
  e = select(e, (float8)(INFINITY), x > 88.0f);
  e = select(e, (float8)(0.0f), x < -86.0f);
  return select(e, x, isnan(x));
}

// (sin x, cos x) to a few ulps for |x| <= 1000: x = k pi/2 + r with |r| <= pi/4 (pi/2 in three
// parts), Taylor series of sin r to r^9 and cos r to r^10, then the quadrant k mod 4.
inline float2 PortableSinCos(float x) {
  const float k = rint(x * 0.636619747f);
  const float r = ((x - k * 1.5703125f) - k * 4.83751297e-04f) - k * 7.54979013e-08f;
  const float r2 = r * r;
  float s = 2.75573188e-06f;  // 1/9!
  s = s * r2 - 1.98412701e-04f;
  s = s * r2 + 8.33333377e-03f;
  s = s * r2 - 1.66666672e-01f;
  s = s * r2 * r + r;
  float c = -2.75573200e-07f;  // -1/10!
  c = c * r2 + 2.48015876e-05f;
  c = c * r2 - 1.38888892e-03f;
  c = c * r2 + 4.16666679e-02f;
  c = c * r2 - 0.5f;
  c = c * r2 + 1.0f;
  switch ((int)k & 3) {
    case 0: return (float2)(s, c);
    case 1: return (float2)(c, -s);
    case 2: return (float2)(-s, -c);
    default: return (float2)(-c, s);
  }
}

inline float Dot3(float3 a, float3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

inline float3 Cross3(float3 a, float3 b) {
  return (float3)(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

inline float3 Normalize3(float3 v) { return v * (1.0f / sqrt(Dot3(v, v))); }

// Source-camera parameter block (host: src/mvs/source_params.cpp, PackSourceParams):
//   [0..8] B = K_s R_rs K_r^-1 row-major, [9..11] k = K_s t_rs (PlaneHomography),
//   [12..15] the reference's K_r^-1 as 1/fx, 1/fy, -cx/fx, -cy/fy,
//   [16..24] C = K_r R_rs^T K_s^-1 row-major, [25..27] e = K_r R_rs^T t_rs (GeometricCost's
//   way back), [28..31] unused (0).
#define SRC_PARAM_STRIDE 32

// ---------------------------------------------------------------------------------------------
// Philox4x32-10 (Salmon et al., SC'11). The 10 rounds use the published multipliers and Weyl
// constants; mul_hi gives the upper 32 bits of the 64-bit product.
inline uint4 Philox4x32(uint4 counter, uint2 key) {
  for (int round = 0; round < 10; ++round) {
    const uint hi0 = mul_hi(0xD2511F53u, counter.x);
    const uint lo0 = 0xD2511F53u * counter.x;
    const uint hi1 = mul_hi(0xCD9E8D57u, counter.z);
    const uint lo1 = 0xCD9E8D57u * counter.z;
    counter = (uint4)(hi1 ^ counter.y ^ key.x, lo1, hi0 ^ counter.w ^ key.y, lo0);
    key.x += 0x9E3779B9u;
    key.y += 0xBB67AE85u;
  }
  return counter;
}

// Uniform float in [0, 1) from the top 24 bits: exact on every device.
inline float UniformFromBits(uint bits) { return (float)(bits >> 8) * (1.0f / 16777216.0f); }

// One random stream per (view, pixel, iteration, purpose); `draw` counts the blocks taken.
typedef struct {
  uint4 counter;
  uint2 key;
  uint4 block;
  int used;  // how many of block's four words were handed out
} RandomStream;

inline RandomStream MakeStream(uint seed_lo, uint seed_hi, uint view, uint pixel, uint iteration,
                               uint purpose) {
  RandomStream s;
  s.counter = (uint4)(pixel, iteration, purpose << 16, view);
  s.key = (uint2)(seed_lo, seed_hi);
  s.block = (uint4)(0u, 0u, 0u, 0u);
  s.used = 4;
  return s;
}

inline float NextUniform(RandomStream* s) {
  if (s->used == 4) {
    s->block = Philox4x32(s->counter, s->key);
    s->counter.z += 1u;  // next block of the same stream
    s->used = 0;
  }
  uint bits;
  switch (s->used) {
    case 0: bits = s->block.x; break;
    case 1: bits = s->block.y; break;
    case 2: bits = s->block.z; break;
    default: bits = s->block.w; break;
  }
  s->used += 1;
  return UniformFromBits(bits);
}

// ---------------------------------------------------------------------------------------------
// Geometry. K is float4 (fx, fy, cx, cy).

// Camera-frame viewing ray through continuous image point (u, v), z = 1.
inline float3 PixelRay(float4 K, float u, float v) {
  return (float3)((u - K.z) / K.x, (v - K.w) / K.y, 1.0f);
}

// Bit-for-bit equality of two planes (as the bits, so -0 and 0 differ and NaN equals itself):
// equal bits give equal costs, which is what CheckerboardUpdate relies on to skip a duplicate.
inline bool SamePlaneBits(float4 a, float4 b) {
  const uint4 x = as_uint4(a), y = as_uint4(b);
  return x.x == y.x && x.y == y.y && x.z == y.z && x.w == y.w;
}

// Depth (camera z) of the plane along `ray` (PixelRay); <= 0 or inf if behind/parallel. The
// *OnRay forms serve callers that try many planes at one pixel (the refinements): the ray's
// two divisions once, the same bits as the (u, v) forms.
inline float DepthOnRay(float4 plane, float3 ray) {
  const float denom = plane.x * ray.x + plane.y * ray.y + plane.z * ray.z;
  return -plane.w / denom;
}

// Depth (camera z) of the plane at continuous image point (u, v); <= 0 or inf if behind/parallel.
inline float DepthFromPlane(float4 K, float4 plane, float u, float v) {
  return DepthOnRay(plane, PixelRay(K, u, v));
}

// Plane distance d = -n.X for the point at depth `depth` on `ray` (PixelRay).
inline float PlaneDistanceOnRay(float3 normal, float3 ray, float depth) {
  const float3 X = ray * depth;
  return -(normal.x * X.x + normal.y * X.y + normal.z * X.z);
}

// Plane distance d = -n.X for the point at depth `depth` on the ray through (u, v).
inline float PlaneDistance(float4 K, float3 normal, float u, float v, float depth) {
  return PlaneDistanceOnRay(normal, PixelRay(K, u, v), depth);
}

// H = K_s (R_rs - t_rs n^T / d) K_r^-1, row-major 3x3 into h[9], as B - k m^T with
// m = K_r^-T n / d: B and k are the source's (packed in double on the host), m is the plane's.
// One division and 15 products and sums per plane and source (the product of the three
// matrices took three divisions and about 50).
//
// m depends on the plane and the reference's K_r^-1 only ([12..15] of every source's block hold
// the same values), so the callers that project one plane into every source take it once
// (PlaneReferenceTerm) and build each source's H from it (HomographyFromReferenceTerm): the
// same operations, so the same bits as PlaneHomography, without a division per source.
inline float3 PlaneReferenceTerm(__global const float* sp, float4 plane) {
  const float inv_d = 1.0f / plane.w;
  return (float3)(plane.x * sp[12] * inv_d, plane.y * sp[13] * inv_d,
                  (plane.x * sp[14] + plane.y * sp[15] + plane.z) * inv_d);
}

inline void HomographyFromReferenceTerm(__global const float* sp, float3 m, float* h) {
  for (int r = 0; r < 3; ++r) {
    const float k = sp[9 + r];
    h[3 * r + 0] = sp[3 * r + 0] - k * m.x;
    h[3 * r + 1] = sp[3 * r + 1] - k * m.y;
    h[3 * r + 2] = sp[3 * r + 2] - k * m.z;
  }
}

inline void PlaneHomography(__global const float* sp, float4 plane, float* h) {
  HomographyFromReferenceTerm(sp, PlaneReferenceTerm(sp, plane), h);
}

// Applies h to (u, v, 1); returns (u', v', w) with the un-normalised third coordinate w, which
// is positive exactly when the plane point lies in front of the source camera.
inline float3 ApplyHomography(const float* h, float u, float v) {
  const float w = h[6] * u + h[7] * v + h[8];
  const float iw = 1.0f / w;
  return (float3)((h[0] * u + h[1] * v + h[2]) * iw, (h[3] * u + h[4] * v + h[5]) * iw, w);
}

// The four texels and weights of a bilinear sample at continuous (u, v) (pixel centres at
// half-integers) of a width x height image, clamped to the edge: corners (x0, y0) .. (x1, y1),
// weights ax, ay towards x1, y1.
typedef struct {
  int x0, y0, x1, y1;
  float ax, ay;
} BilinearCorners;

inline BilinearCorners BilinearCornersAt(int width, int height, float u, float v) {
  BilinearCorners c;
  const float px = clamp(u - 0.5f, 0.0f, (float)(width - 1));
  const float py = clamp(v - 0.5f, 0.0f, (float)(height - 1));
  c.x0 = min((int)px, width - 1);
  c.y0 = min((int)py, height - 1);
  c.x1 = min(c.x0 + 1, width - 1);
  c.y1 = min(c.y0 + 1, height - 1);
  c.ax = px - (float)c.x0;
  c.ay = py - (float)c.y0;
  return c;
}

// The bilinear blend of the corner values a (x0, y0), b (x1, y0), c (x0, y1), d (x1, y1).
inline float BilinearBlend(const BilinearCorners* k, float a, float b, float c, float d) {
  const float top = a * (1.0f - k->ax) + b * k->ax;
  const float bottom = c * (1.0f - k->ax) + d * k->ax;
  return top * (1.0f - k->ay) + bottom * k->ay;
}

// Bilinear sample at continuous (u, v) of a width x height image at `image`, clamped to the edge.
inline float SampleBilinear(__global const float* image, int width, int height, float u, float v) {
  const BilinearCorners k = BilinearCornersAt(width, height, u, v);
  return BilinearBlend(&k, image[k.y0 * width + k.x0], image[k.y0 * width + k.x1],
                       image[k.y1 * width + k.x0], image[k.y1 * width + k.x1]);
}

// The 4-neighbour Laplacian of the image at pixel (x, y), neighbours clamped into the image.
// Computed where it is needed from the image itself: the pixels around a projected window
// centre are in the lines the window's samples have just read, while a Laplacian image of its
// own doubles the bytes the sources occupy (C++ twin: reference::LaplacianAt).
inline float LaplacianAt(__global const float* image, int width, int height, int x, int y) {
  const int xm = max(x - 1, 0), xp = min(x + 1, width - 1);
  const int ym = max(y - 1, 0), yp = min(y + 1, height - 1);
  return image[ym * width + x] + image[yp * width + x] + image[y * width + xm] +
         image[y * width + xp] - 4.0f * image[y * width + x];
}

// SampleBilinear of the image's Laplacian (LaplacianAt at the four corners).
inline float SampleLaplacianBilinear(__global const float* image, int width, int height, float u,
                                     float v) {
  const BilinearCorners k = BilinearCornersAt(width, height, u, v);
  return BilinearBlend(&k, LaplacianAt(image, width, height, k.x0, k.y0),
                       LaplacianAt(image, width, height, k.x1, k.y0),
                       LaplacianAt(image, width, height, k.x0, k.y1),
                       LaplacianAt(image, width, height, k.x1, k.y1));
}

// The 2 x 2 neighbourhoods of 8 lanes, each read by two vload2 from one base index (there is
// no vector gather in OpenCL C, so every lane's index has to be moved to a scalar register: one
// per lane, not one per row and lane). The top-left corner (x0, y0) stops one short of the last
// column and row (SampleCorner8), so the right and lower neighbours are always x0 + 1 and
// y0 + 1. A 1-pixel-wide level keeps x0 = 0 and ax = 0 (the neighbour read is weighted by 0; the
// host pads the image buffer by one finite float so it stays inside), a 1-pixel-high one reads row
// y0 twice.
inline void GatherQuads8(__global const float* image, int8 i, int row, float8* a, float8* b,
                         float8* c, float8* d) {
  __global const float* p0 = image + i.s0; __global const float* p1 = image + i.s1;
  __global const float* p2 = image + i.s2; __global const float* p3 = image + i.s3;
  __global const float* p4 = image + i.s4; __global const float* p5 = image + i.s5;
  __global const float* p6 = image + i.s6; __global const float* p7 = image + i.s7;
  // The pairs go into one float16 per row (8 64-bit inserts) and are split by even / odd lanes
  // (2 permutes), instead of 16 single-float inserts per row.
  const float16 top = (float16)(vload2(0, p0), vload2(0, p1), vload2(0, p2), vload2(0, p3),
                                vload2(0, p4), vload2(0, p5), vload2(0, p6), vload2(0, p7));
  const float16 bottom =
      (float16)(vload2(0, p0 + row), vload2(0, p1 + row), vload2(0, p2 + row), vload2(0, p3 + row),
                vload2(0, p4 + row), vload2(0, p5 + row), vload2(0, p6 + row), vload2(0, p7 + row));
  *a = top.even;
  *b = top.odd;
  *c = bottom.even;
  *d = bottom.odd;
}

// Bilinear samples of the matching cost's inner loop at 8 positions (qx, qy) given relative to
// the pixel corners, i.e. u - 0.5 and v - 0.5 of SampleBilinear's centre convention (cost.cl
// folds the half-pixel shift into the homography). Each interpolation is one fused
// multiply-add, a + t (b - a): fma rounds once, the same on every device and in the C++ twin
// (std::fma), and it is 2 operations instead of 3 with contraction off. At px = width - 1
// exactly (ax = 1) this gives a + (b - a), b to within rounding.
// Its two halves, shared with the other samplers of bench_sampling (bench/sampling/):
// CornerTexels8 clamps the 8 positions into the image and returns each
// lane's upper-left texel index with the weights (ax, ay) towards its right and lower
// neighbours; BilinearFromCorners8 interpolates the corners a b / c d with them.
FORCE_INLINE int8 CornerTexels8(int width, int height, float8 qx, float8 qy, float8* ax,
                                float8* ay) {
  const float8 px = clamp(qx, 0.0f, (float)(width - 1));
  const float8 py = clamp(qy, 0.0f, (float)(height - 1));
  const int8 x0 = min(convert_int8(px), (int8)(max(width - 2, 0)));
  const int8 y0 = min(convert_int8(py), (int8)(max(height - 2, 0)));
  *ax = px - convert_float8(x0);
  *ay = py - convert_float8(y0);
  return y0 * width + x0;
}

FORCE_INLINE float8 BilinearFromCorners8(float8 ax, float8 ay, float8 a, float8 b, float8 c,
                                         float8 d) {
  const float8 top = fma(ax, b - a, a);
  const float8 bottom = fma(ax, d - c, c);
  return fma(ay, bottom - top, top);
}

inline float8 SampleCorner8(__global const float* image, int width, int height, float8 qx,
                            float8 qy) {
  float8 ax, ay, a, b, c, d;
  const int8 i = CornerTexels8(width, height, qx, qy, &ax, &ay);
  GatherQuads8(image, i, height > 1 ? width : 0, &a, &b, &c, &d);
  return BilinearFromCorners8(ax, ay, a, b, c, d);
}

// SampleCorner8 on 4 positions (the last, half-full chunk of a window, see cost.cl).
inline float4 SampleCorner4(__global const float* image, int width, int height, float4 qx,
                            float4 qy) {
  const float4 px = clamp(qx, 0.0f, (float)(width - 1));
  const float4 py = clamp(qy, 0.0f, (float)(height - 1));
  const int4 x0 = min(convert_int4(px), (int4)(max(width - 2, 0)));
  const int4 y0 = min(convert_int4(py), (int4)(max(height - 2, 0)));
  const float4 ax = px - convert_float4(x0);
  const float4 ay = py - convert_float4(y0);
  const int4 i = y0 * width + x0;
  const int row = height > 1 ? width : 0;
  __global const float* p0 = image + i.s0; __global const float* p1 = image + i.s1;
  __global const float* p2 = image + i.s2; __global const float* p3 = image + i.s3;
  const float2 t0 = vload2(0, p0), t1 = vload2(0, p1), t2 = vload2(0, p2), t3 = vload2(0, p3);
  const float2 b0 = vload2(0, p0 + row), b1 = vload2(0, p1 + row), b2 = vload2(0, p2 + row),
               b3 = vload2(0, p3 + row);
  const float4 a = (float4)(t0.x, t1.x, t2.x, t3.x), b = (float4)(t0.y, t1.y, t2.y, t3.y);
  const float4 c = (float4)(b0.x, b1.x, b2.x, b3.x), d = (float4)(b0.y, b1.y, b2.y, b3.y);
  const float4 top = fma(ax, b - a, a);
  const float4 bottom = fma(ax, d - c, c);
  return fma(ay, bottom - top, top);
}

inline float HorizontalSum8(float8 a) {
  const float4 b = a.lo + a.hi;
  const float2 c = b.lo + b.hi;
  return c.x + c.y;
}

// Uniform random unit normal (Marsaglia 1972), flipped to face the camera along `ray`.
inline float3 RandomNormal(RandomStream* rng, float3 ray) {
  float q1, q2, s;
  int tries = 0;
  do {
    q1 = 2.0f * NextUniform(rng) - 1.0f;
    q2 = 2.0f * NextUniform(rng) - 1.0f;
    s = q1 * q1 + q2 * q2;
    ++tries;
  } while (s >= 1.0f && tries < 64);
  if (s >= 1.0f) {  // 64 rejections in a row: probability 0.2146^64; keep it finite anyway
    q1 = 0.0f; q2 = 0.0f; s = 0.0f;
  }
  const float root = sqrt(1.0f - s);
  float3 n = (float3)(2.0f * q1 * root, 2.0f * q2 * root, 1.0f - 2.0f * s);
  if (Dot3(n, ray) > 0.0f) n = -n;
  return Normalize3(n);
}

// Rotates n by small random angles about x, y, z (each in [-max_angle/2, max_angle/2)); a result
// that faces away from the camera is replaced by n itself (ACMMP's normal perturbation).
inline float3 PerturbNormal(RandomStream* rng, float3 n, float3 ray, float max_angle) {
  const float a1 = (NextUniform(rng) - 0.5f) * max_angle;
  const float a2 = (NextUniform(rng) - 0.5f) * max_angle;
  const float a3 = (NextUniform(rng) - 0.5f) * max_angle;
  const float2 sc1 = PortableSinCos(a1), sc2 = PortableSinCos(a2), sc3 = PortableSinCos(a3);
  const float s1 = sc1.x, c1 = sc1.y;
  const float s2 = sc2.x, c2 = sc2.y;
  const float s3 = sc3.x, c3 = sc3.y;
  // R = Rx(a1) * Ry(a2) * Rz(a3)
  const float r00 = c2 * c3, r01 = -c2 * s3, r02 = s2;
  const float r10 = c1 * s3 + c3 * s1 * s2, r11 = c1 * c3 - s1 * s2 * s3, r12 = -c2 * s1;
  const float r20 = s1 * s3 - c1 * c3 * s2, r21 = c3 * s1 + c1 * s2 * s3, r22 = c1 * c2;
  float3 p = (float3)(r00 * n.x + r01 * n.y + r02 * n.z, r10 * n.x + r11 * n.y + r12 * n.z,
                      r20 * n.x + r21 * n.y + r22 * n.z);
  if (Dot3(p, ray) >= 0.0f) p = n;
  return Normalize3(p);
}

// Rodrigues' rotation of v about the unit axis k by angle theta (full formula: it preserves
// |v| for any axis, not only for k perpendicular to v).
inline float3 RotateRodrigues(float3 v, float3 k, float theta) {
  const float2 sc = PortableSinCos(theta);
  const float c = sc.y, s = sc.x;
  return v * c + Cross3(k, v) * s + k * (Dot3(k, v) * (1.0f - c));
}

// A random unit vector perpendicular to the unit vector n.
inline float3 RandomPerpendicular(RandomStream* rng, float3 n) {
  const float phi = 2.0f * M_PI_F * NextUniform(rng);
  const float3 helper = fabs(n.x) < 0.9f ? (float3)(1.0f, 0.0f, 0.0f) : (float3)(0.0f, 1.0f, 0.0f);
  const float3 a = Normalize3(Cross3(n, helper));
  const float3 b = Cross3(n, a);
  const float2 sc = PortableSinCos(phi);
  return a * sc.y + b * sc.x;
}

// The sides (L_h, L_v) of a patch of side L deformed by the boundary distances
// b = (d_l, d_r, d_u, d_d) (DESIGN §3.3; the cost window and the propagation patch follow the
// same rule): L_h = 2L (d_l + d_r) / S and L_v = 2L (d_u + d_d) / S with S = d_l + d_r + d_u +
// d_d > 0, each clipped to [min_side, 4L], so that a square instance keeps an L x L patch.
// C++ twin: reference::DeformedSides.
inline float2 DeformedSides(uchar4 b, float L, float min_side) {
  const float dl = b.x, dr = b.y, du = b.z, dd = b.w;
  const float sum = dl + dr + du + dd;
  return (float2)(clamp(2.0f * L * (dl + dr) / sum, min_side, 4.0f * L),
                  clamp(2.0f * L * (du + dd) / sum, min_side, 4.0f * L));
}
