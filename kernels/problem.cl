// problem.cl — the per-problem view of the device buffers that every PatchMatch kernel reads,
// and the weighted multi-view cost of one plane (DESIGN §3.4, §3.10).
//
// What it computes: the aggregated cost of §3.5 per source,
//   C_ag,j = w_ms C_ms,j + w_rp C_rp,j + w_pc C_pc,j
// (C_rp only in geometric passes; C_pc = min(|lap I_s(p_s) - lap I_r(p)| / 255, 2), the
// truncated Laplacian difference at the window centre), and WeightedCost =
// sum_j v_j C_ag,j / sum_j v_j over the sources with view weight v_j > 0.
//
// Defines: NUM_SOURCES.

#define PHOTO_CONSISTENCY_CAP 2.0f

typedef struct {
  __global const float* images;      // every level of the reference and the sources
  int width, height;                 // reference size at level 0, pixels
  float4 K;                          // reference fx, fy, cx, cy at level 0
  __global const float* src_params;  // NUM_SOURCES blocks of SRC_PARAM_STRIDE
  __global const int* view_info;     // 1 + NUM_SOURCES blocks of VIEW_INFO_STRIDE
  __global const uchar4* boundaries; // reference boundary distances, all levels
  __global const float* src_depths;  // source depth maps (geometric passes)
  __global const float* laplacians;  // level-0 Laplacians, same offsets as images
  int geometric;                     // 1 in geometric passes
  float w_ms;                        // weight of the multi-scale NCC cost
  float geom_weight;                 // w_rp, weight of the reprojection term
  float w_pc;                        // weight of the Laplacian photo-consistency term
  float geom_max_cost;               // pixels
  float depth_min, depth_max;        // scene units
} Problem;

inline float SourceGeometricCost(const Problem* pb, int x, int y, float4 plane, int j) {
  __global const int* si = pb->view_info + (j + 1) * VIEW_INFO_STRIDE;
  return GeometricCost(pb->K, x, y, plane, pb->src_params + j * SRC_PARAM_STRIDE,
                       pb->src_depths + si[VIEW_INFO_EXTRA], si[0], si[1], pb->geom_max_cost);
}

// C_pc of `plane` at (x, y) against source j.
inline float SourcePhotoConsistency(const Problem* pb, int x, int y, float4 plane, int j) {
  float h[9];
  PlaneHomography(pb->K, pb->src_params + j * SRC_PARAM_STRIDE, plane, h);
  const float3 c = ApplyHomography(h, (float)x + 0.5f, (float)y + 0.5f);
  __global const int* si = pb->view_info + (j + 1) * VIEW_INFO_STRIDE;
  if (!(c.z > 0.0f)) return PHOTO_CONSISTENCY_CAP;
  const float ls = SampleBilinear(pb->laplacians + si[2], si[0], si[1], c.x, c.y);
  const float lr = pb->laplacians[pb->view_info[2] + y * pb->width + x];
  return fmin(fabs(ls - lr) * (1.0f / 255.0f), PHOTO_CONSISTENCY_CAP);
}

// The terms of C_ag,j besides w_ms C_ms,j.
inline float ExtraCost(const Problem* pb, int x, int y, float4 plane, int j) {
  float extra = 0.0f;
  if (pb->geometric) extra += pb->geom_weight * SourceGeometricCost(pb, x, y, plane, j);
  if (pb->w_pc > 0.0f) extra += pb->w_pc * SourcePhotoConsistency(pb, x, y, plane, j);
  return extra;
}

inline float WeightedCost(const Problem* pb, const RefPatch* patch, int x, int y, float4 plane,
                          const float* weights, float weight_sum, uint* evals) {
  float acc = 0.0f;
  for (int j = 0; j < NUM_SOURCES; ++j) {
    if (weights[j] > 0.0f) {
      const float c = pb->w_ms * SourceCost(patch, pb->K, x, y, plane, pb->src_params, pb->view_info, pb->images, j) +
                      ExtraCost(pb, x, y, plane, j);
      acc += weights[j] * c;
      *evals += 1u;
    }
  }
  return acc / weight_sum;
}

inline bool DepthInRange(const Problem* pb, float depth) {
  return depth >= pb->depth_min && depth <= pb->depth_max;
}

#define PROBLEM_ARGS                                                                     \
  __global const float *images, int width, int height, float4 K,                        \
      __global const float *src_params, __global const int *view_info,                  \
      __global const uchar4 *boundaries, __global const float *src_depths,              \
      __global const float *laplacians, int geometric, float w_ms, float geom_weight,   \
      float w_pc,                                                                        \
      float geom_max_cost, float depth_min, float depth_max

#define MAKE_PROBLEM(pb)                                                                 \
  Problem pb;                                                                            \
  pb.images = images; pb.width = width; pb.height = height; pb.K = K;                   \
  pb.src_params = src_params; pb.view_info = view_info; pb.boundaries = boundaries;     \
  pb.src_depths = src_depths; pb.laplacians = laplacians;                                \
  pb.geometric = geometric; pb.w_ms = w_ms; pb.geom_weight = geom_weight; pb.w_pc = w_pc; \
  pb.geom_max_cost = geom_max_cost;                                                      \
  pb.depth_min = depth_min; pb.depth_max = depth_max
