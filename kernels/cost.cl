// cost.cl — matching cost terms of DESIGN §3.3 (square patch) and §3.10 (geometric term).
//
// What it computes: the reference half of a bilateral-weighted NCC window (sample values
// relative to the centre, normalised bilateral weights, weighted mean and variance), built once
// per pixel; the source half for one plane hypothesis through its homography, giving the cost
// clamp(1 - rho, 0, 2); and the forward-backward reprojection error into a source depth map,
// capped. C++ twins: src/mvs/reference/cost_reference.{h,cpp}.
//
// Defines: WINDOW_RADIUS (pixels, e.g. 5), WINDOW_STEP (pixels between samples, e.g. 2),
//          SIGMA_SPATIAL, SIGMA_COLOR (floats, e.g. 5.0f, 3.0f); MIN_REF_VARIANCE (gray
//          levels squared, optional: reference windows flatter than this are not matched).

#define SAMPLES_PER_AXIS ((2 * WINDOW_RADIUS) / WINDOW_STEP + 1)
#define NUM_SAMPLES (SAMPLES_PER_AXIS * SAMPLES_PER_AXIS)
#define MIN_VARIANCE 1e-5f
#ifndef MIN_REF_VARIANCE
#define MIN_REF_VARIANCE MIN_VARIANCE
#endif

typedef struct {
  float value[NUM_SAMPLES];   // I_r(sample) - I_r(centre), samples row by row
  float weight[NUM_SAMPLES];  // bilateral weights normalised to sum 1
  float mean;                 // weighted mean of value
  float var;                  // weighted variance of value
} RefPatch;

// Window offsets run -WINDOW_RADIUS, -WINDOW_RADIUS + WINDOW_STEP, ... <= WINDOW_RADIUS.
inline void BuildRefPatch(__global const float* image, int width, int height, int x, int y,
                          RefPatch* patch) {
  const float centre = image[y * width + x];
  const float spatial_scale = 1.0f / (2.0f * SIGMA_SPATIAL * SIGMA_SPATIAL);
  const float color_scale = 1.0f / (2.0f * SIGMA_COLOR * SIGMA_COLOR);
  float sum_w = 0.0f;
  int k = 0;
  for (int dy = -WINDOW_RADIUS; dy <= WINDOW_RADIUS; dy += WINDOW_STEP) {
    const int yy = clamp(y + dy, 0, height - 1);
    for (int dx = -WINDOW_RADIUS; dx <= WINDOW_RADIUS; dx += WINDOW_STEP) {
      const int xx = clamp(x + dx, 0, width - 1);
      const float v = image[yy * width + xx] - centre;
      const float w = exp(-sqrt((float)(dx * dx + dy * dy)) * spatial_scale - fabs(v) * color_scale);
      patch->value[k] = v;
      patch->weight[k] = w;
      sum_w += w;
      ++k;
    }
  }
  const float inv = 1.0f / sum_w;
  float mean = 0.0f, sq = 0.0f;
  for (int i = 0; i < NUM_SAMPLES; ++i) {
    patch->weight[i] *= inv;
    mean += patch->weight[i] * patch->value[i];
    sq += patch->weight[i] * patch->value[i] * patch->value[i];
  }
  patch->mean = mean;
  patch->var = sq - mean * mean;
}

// Bilateral NCC cost of the plane whose homography is h, at reference pixel (x, y), against
// the source image `src` (src_width x src_height). COST_MAX when the window centre projects
// outside the source or behind it, or when either window has (almost) no variance.
inline float BilateralNccCost(const RefPatch* patch, int x, int y, const float* h,
                              __global const float* src, int src_width, int src_height) {
  const float3 c = ApplyHomography(h, (float)x + 0.5f, (float)y + 0.5f);
  if (!(c.z > 0.0f) || !(c.x >= 0.0f) || !(c.x < (float)src_width) || !(c.y >= 0.0f) ||
      !(c.y < (float)src_height)) {
    return COST_MAX;
  }
  float shift = 0.0f, mean = 0.0f, sq = 0.0f, cross = 0.0f;
  int k = 0;
  for (int dy = -WINDOW_RADIUS; dy <= WINDOW_RADIUS; dy += WINDOW_STEP) {
    for (int dx = -WINDOW_RADIUS; dx <= WINDOW_RADIUS; dx += WINDOW_STEP) {
      const float3 q = ApplyHomography(h, (float)(x + dx) + 0.5f, (float)(y + dy) + 0.5f);
      float s = SampleBilinear(src, src_width, src_height, q.x, q.y);
      if (k == 0) shift = s;  // shifting by a constant keeps the float sums well conditioned
      s -= shift;
      const float w = patch->weight[k];
      mean += w * s;
      sq += w * s * s;
      cross += w * s * patch->value[k];
      ++k;
    }
  }
  const float var = sq - mean * mean;
  if (patch->var < MIN_REF_VARIANCE || var < MIN_VARIANCE) return COST_MAX;
  const float cov = cross - mean * patch->mean;
  const float ncc = cov / sqrt(patch->var * var);
  return clamp(1.0f - ncc, 0.0f, COST_MAX);
}

// Photometric cost of `plane` at (x, y) against source j.
inline float SourceCost(const RefPatch* patch, float4 Kr, int x, int y, float4 plane,
                        __global const float* src_params, __global const int* src_info,
                        __global const float* images, int j) {
  float h[9];
  __global const float* sp = src_params + j * SRC_PARAM_STRIDE;
  PlaneHomography(Kr, sp, plane, h);
  __global const int* si = src_info + j * SRC_INFO_STRIDE;
  return BilateralNccCost(patch, x, y, h, images + si[2], si[0], si[1]);
}

// Forward-backward reprojection error (pixels) of the plane point at (x, y) through source j's
// depth map, capped at max_cost; an invalid (0) or missing source depth gives max_cost.
inline float GeometricCost(float4 Kr, int x, int y, float4 plane, __global const float* sp,
                           __global const float* src_depth, int src_width, int src_height,
                           float max_cost) {
  const float u = (float)x + 0.5f, v = (float)y + 0.5f;
  const float depth = DepthFromPlane(Kr, plane, u, v);
  if (!(depth > 0.0f)) return max_cost;
  const float3 X = PixelRay(Kr, u, v) * depth;
  const float3 Xs = (float3)(sp[0] * X.x + sp[1] * X.y + sp[2] * X.z + sp[9],
                             sp[3] * X.x + sp[4] * X.y + sp[5] * X.z + sp[10],
                             sp[6] * X.x + sp[7] * X.y + sp[8] * X.z + sp[11]);
  if (!(Xs.z > 0.0f)) return max_cost;
  const float us = sp[12] * Xs.x / Xs.z + sp[14];
  const float vs = sp[13] * Xs.y / Xs.z + sp[15];
  if (!(us >= 0.0f) || !(us < (float)src_width) || !(vs >= 0.0f) || !(vs < (float)src_height)) {
    return max_cost;
  }
  const float ds = src_depth[(int)vs * src_width + (int)us];
  if (!(ds > 0.0f)) return max_cost;
  const float3 Y = (float3)((us - sp[14]) / sp[12] * ds, (vs - sp[15]) / sp[13] * ds, ds);
  // Back to the reference frame: X = R_rs^T (Y - t_rs).
  const float3 Z = (float3)(Y.x - sp[9], Y.y - sp[10], Y.z - sp[11]);
  const float3 Xr = (float3)(sp[0] * Z.x + sp[3] * Z.y + sp[6] * Z.z,
                             sp[1] * Z.x + sp[4] * Z.y + sp[7] * Z.z,
                             sp[2] * Z.x + sp[5] * Z.y + sp[8] * Z.z);
  if (!(Xr.z > 0.0f)) return max_cost;
  const float ub = Kr.x * Xr.x / Xr.z + Kr.z;
  const float vb = Kr.y * Xr.y / Xr.z + Kr.w;
  const float err = sqrt((u - ub) * (u - ub) + (v - vb) * (v - vb));
  return fmin(err, max_cost);
}
