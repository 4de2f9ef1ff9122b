// problem.cl — the per-problem view of the device buffers that every PatchMatch kernel reads,
// and the weighted multi-view cost of one plane (DESIGN §3.4, §3.10).
//
// What it computes: WeightedCost = sum_j w_j (C_photo,j + lambda C_geom,j) / sum_j w_j over
// the sources with w_j > 0, lambda = 0 in the photometric pass.
//
// Defines: NUM_SOURCES.

typedef struct {
  __global const float* images;      // every level of the reference and the sources
  int width, height;                 // reference size at level 0, pixels
  float4 K;                          // reference fx, fy, cx, cy at level 0
  __global const float* src_params;  // NUM_SOURCES blocks of SRC_PARAM_STRIDE
  __global const int* view_info;     // 1 + NUM_SOURCES blocks of VIEW_INFO_STRIDE
  __global const uchar4* boundaries; // reference boundary distances, all levels
  __global const float* src_depths;  // source depth maps (geometric passes)
  int geometric;                     // 1 in geometric passes
  float geom_weight;                 // lambda
  float geom_max_cost;               // pixels
  float depth_min, depth_max;        // scene units
} Problem;

inline float SourceGeometricCost(const Problem* pb, int x, int y, float4 plane, int j) {
  __global const int* si = pb->view_info + (j + 1) * VIEW_INFO_STRIDE;
  return GeometricCost(pb->K, x, y, plane, pb->src_params + j * SRC_PARAM_STRIDE,
                       pb->src_depths + si[VIEW_INFO_EXTRA], si[0], si[1], pb->geom_max_cost);
}

inline float WeightedCost(const Problem* pb, const RefPatch* patch, int x, int y, float4 plane,
                          const float* weights, float weight_sum, uint* evals) {
  float acc = 0.0f;
  for (int j = 0; j < NUM_SOURCES; ++j) {
    if (weights[j] > 0.0f) {
      float c = SourceCost(patch, pb->K, x, y, plane, pb->src_params, pb->view_info, pb->images, j);
      if (pb->geometric) c += pb->geom_weight * SourceGeometricCost(pb, x, y, plane, j);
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
      int geometric, float geom_weight,                                                  \
      float geom_max_cost, float depth_min, float depth_max

#define MAKE_PROBLEM(pb)                                                                 \
  Problem pb;                                                                            \
  pb.images = images; pb.width = width; pb.height = height; pb.K = K;                   \
  pb.src_params = src_params; pb.view_info = view_info; pb.boundaries = boundaries;     \
  pb.src_depths = src_depths;                                                            \
  pb.geometric = geometric; pb.geom_weight = geom_weight; pb.geom_max_cost = geom_max_cost; \
  pb.depth_min = depth_min; pb.depth_max = depth_max
