// problem.cl — the per-problem view of the device buffers that every PatchMatch kernel reads,
// and the weighted multi-view cost of one plane (DESIGN §3.4, §3.10).
//
// What it computes: the aggregated cost of §3.5 per source,
//   C_ag,j = w_ms C_ms,j + w_rp C_rp,j + w_pc C_pc,j
// (C_rp only in geometric passes; C_pc = min(|lap I_s(p_s) - lap I_r(p)| / 255, 2), the
// truncated Laplacian difference at the window centre), and WeightedCost =
// sum_j v_j C_ag,j / sum_j v_j over the sources with view weight v_j > 0.
//
// With PLANAR_PRIOR (ACMP's planar prior, --PatchMatch.planar_prior): every aggregated cost
// (WeightedCost, the propagation candidates, the init cost) goes through PriorAdjustedCost,
// see PlanarPriorCost below.
//
// Defines: NUM_SOURCES; PLANAR_PRIOR (optional); CACHE_HINTS (optional: prefetch hints, CPUs).

#define PHOTO_CONSISTENCY_CAP 2.0f

typedef struct {
  __global const float* images;      // every level of the reference and the sources
  int width, height;                 // reference size at level 0, pixels
  float4 K;                          // reference fx, fy, cx, cy at level 0
  __global const float* src_params;  // NUM_SOURCES blocks of SRC_PARAM_STRIDE
  __global const int* view_info;     // 1 + NUM_SOURCES blocks of VIEW_INFO_STRIDE
  __global const uchar4* boundaries; // reference boundary distances, all levels
  __global const float* src_depths;  // source depth maps (geometric passes)
  int geometric;                     // 1 in geometric passes
  float w_ms;                        // weight of the multi-scale NCC cost
  float geom_weight;                 // w_rp, weight of the reprojection term
  float w_pc;                        // weight of the Laplacian photo-consistency term
  float geom_max_cost;               // pixels
  float depth_min, depth_max;        // scene units
  __global const float4* priors;     // PLANAR_PRIOR: per pixel (n, depth), depth 0 = no prior
} Problem;

// C_rp against source j of a plane whose depth at (x, y) is `depth` (PlaneDepthForTerms).
FORCE_INLINE float SourceGeometricCost(const Problem* pb, int x, int y, float depth, int j) {
  __global const int* si = pb->view_info + (j + 1) * VIEW_INFO_STRIDE;
  return GeometricCostAtDepth((float)x + 0.5f, (float)y + 0.5f, depth,
                              pb->src_params + j * SRC_PARAM_STRIDE,
                              pb->src_depths + si[VIEW_INFO_EXTRA], si[0], si[1],
                              pb->geom_max_cost);
}

// The plane's depth at (x, y) where the extra terms need it (geometric passes), else 0:
// computed once per plane, not once per source.
inline float PlaneDepthForTerms(const Problem* pb, int x, int y, float4 plane) {
  return pb->geometric ? DepthFromPlane(pb->K, plane, (float)x + 0.5f, (float)y + 0.5f) : 0.0f;
}

// C_pc at (x, y) against source j of the plane whose projected pixel centre there is `centre`
// (PlaneInSource.centre; C++ twin: reference::SourcePhotoConsistency, which projects itself):
// the level-0 Laplacians of both images, computed from the images (LaplacianAt).
FORCE_INLINE float SourcePhotoConsistencyAt(const Problem* pb, int x, int y, float3 centre, int j) {
  __global const int* si = pb->view_info + (j + 1) * VIEW_INFO_STRIDE;
  if (!(centre.z > 0.0f)) return PHOTO_CONSISTENCY_CAP;
  const float ls = SampleLaplacianBilinear(pb->images + si[2], si[0], si[1], centre.x, centre.y);
  const float lr = LaplacianAt(pb->images + pb->view_info[2], pb->width, pb->height, x, y);
  return fmin(fabs(ls - lr) * (1.0f / 255.0f), PHOTO_CONSISTENCY_CAP);
}

// The terms of C_ag,j besides w_ms C_ms,j of a plane with depth `depth` at (x, y)
// (PlaneDepthForTerms). `view`: the plane projected into source j, read only when w_pc > 0
// (ProjectIntoSources provides it then).
FORCE_INLINE float ExtraCost(const Problem* pb, int x, int y, float depth,
                             const PlaneInSource* view, int j) {
  float extra = 0.0f;
  if (pb->geometric) extra += pb->geom_weight * SourceGeometricCost(pb, x, y, depth, j);
  if (pb->w_pc > 0.0f) extra += pb->w_pc * SourcePhotoConsistencyAt(pb, x, y, view->centre, j);
  return extra;
}

// C_ag,j from its unweighted terms (C_rp,j read only in geometric passes, C_pc,j only when
// w_pc > 0): w_ms C_ms,j + ExtraCost's sum, with ExtraCost's operations in its order, so it has
// the bits of w_ms * SourceCost(...) + ExtraCost(...) for the same terms.
FORCE_INLINE float AggregatedFromTerms(const Problem* pb, float ms, float rp, float pc) {
  float extra = 0.0f;
  if (pb->geometric) extra += pb->geom_weight * rp;
  if (pb->w_pc > 0.0f) extra += pb->w_pc * pc;
  return pb->w_ms * ms + extra;
}

// Cache hints for ExtraCost's reprojection term: it reads the source depth at the projected
// point, far from anything the matching window touches, and on a CPU that read misses the
// caches. Touching the line of every source before the sources are scored overlaps those
// misses with the window's samples. (C_pc reads the source image around the projected centre,
// whose lines the window's samples have just loaded: LaplacianAt, common.cl.) A hint
// only: no value depends on it (the C++ twin has none). The host defines CACHE_HINTS for CPU
// devices (CacheHintOption, src/mvs/patch_match.cpp); elsewhere, or without __builtin_prefetch,
// the hints compile to nothing.
#if defined(CACHE_HINTS) && defined(__has_builtin)
#if __has_builtin(__builtin_prefetch)
#define CACHE_HINT(p) __builtin_prefetch(p)
#endif
#endif

// Before the sources scored under `weights` (0: every source) are scored: where C_pc is on,
// projects `plane` into each of them once (views[j]) for both the NCC and C_pc, and returns
// views; otherwise returns 0 and SourceCost projects per source itself (an array filled ahead
// cost the default method 5 % of its photometric pass). With CACHE_HINT, in geometric passes,
// it also touches the source depth at the projected point as GeometricCost computes it
// (clamped into the image, so no hint points outside a buffer).
inline const PlaneInSource* ProjectIntoSources(const Problem* pb, int x, int y, float4 plane,
                                               float depth, const float* weights,
                                               PlaneInSource* views) {
  const bool share = pb->w_pc > 0.0f;
#ifdef CACHE_HINT
  if (!share && !pb->geometric) return 0;
  const float u = (float)x + 0.5f, v = (float)y + 0.5f;
#else
  (void)depth;
  if (!share) return 0;
#endif
  const float3 m = share ? PlaneReferenceTerm(pb->src_params, plane) : (float3)(0.0f);
  for (int j = 0; j < NUM_SOURCES; ++j) {
    if (weights && !(weights[j] > 0.0f)) continue;
    __global const float* sp = pb->src_params + j * SRC_PARAM_STRIDE;
    if (share) ProjectPlaneInSource(sp, m, x, y, &views[j]);
#ifdef CACHE_HINT
    __global const int* si = pb->view_info + (j + 1) * VIEW_INFO_STRIDE;
    const int w = si[0], h = si[1];
    if (pb->geometric && depth > 0.0f) {
      const float3 q = ProjectToSource(sp, u, v, depth);
      const int xs = (int)clamp(q.x, 0.0f, (float)(w - 1)), ys = (int)clamp(q.y, 0.0f, (float)(h - 1));
      CACHE_HINT(pb->src_depths + si[VIEW_INFO_EXTRA] + ys * w + xs);
    }
#endif
  }
  return share ? views : 0;
}

// Source j's entry of what ProjectIntoSources returned (0 stays 0).
inline const PlaneInSource* ViewOf(const PlaneInSource* views, int j) { return views ? views + j : 0; }

// ACMP's planar prior (Xu & Tao, AAAI 2020), our formulation. A pixel with a prior plane
// (n_p, d_p) scores hypothesis (n, d) as
//   C' = C + PRIOR_WEIGHT * g(C) * (1 - exp(-E)),
//   E  = ((d - d_p) / d_p)^2 / (2 PRIOR_SIGMA_DEPTH^2) + (1 - n . n_p) / PRIOR_SIGMA_NORMAL^2,
//   g(C) = min(C / PRIOR_FLAT_COST, 1),
// i.e. 1 - (prior likelihood), a Gaussian in relative depth and in the angle between the
// normals (1 - cos t ~ t^2 / 2, so the second term is t^2 / (2 sigma_n^2) without an acos).
// g makes the prior act where the photometric cost is poor: a confident match (C ~ 0.1) is
// barely biased, a poor one (C >= PRIOR_FLAT_COST) gets the full pull; C' stays increasing in
// both C and E, so better photometry or closer agreement with the prior always wins.
// A flat reference window (weighted variance below MIN_REF_VARIANCE at any level, `flat`)
// has C_ms = COST_MAX for every hypothesis: there the photometric term carries no
// information and is replaced by PRIOR_FLAT_COST, so the prior alone ranks the hypotheses and
// one that agrees with it gets a finite cost below --PatchMatch.max_output_cost (1.2).
// Without a prior (d_p <= 0) C is returned unchanged.
// Constants:
//  * PRIOR_SIGMA_DEPTH 1 %: the prior planes come from reliable pixels (cost < 0.1, the plane
//    of a vertex is accurate to well under 1 % on the synthetic scenes), and 1 % is the
//    accuracy the depth maps are judged by; a hypothesis 2 % off pays 86 % of the penalty.
//  * PRIOR_SIGMA_NORMAL 10 deg (0.1745 rad): a triangle's normal comes from three depths a few
//    cells apart and is much noisier than its depth; 1 / sigma^2 = 32.83.
//  * PRIOR_WEIGHT 0.4: a textured pixel whose true plane scores 0.2 keeps it against a wrong
//    prior plane scoring >= 0.3 better photometrically (0.2 + 0.4 * 0.25 < 0.3 + 0); at a flat
//    pixel the cost spans [0.8, 1.2): a hypothesis far from the prior ends at ~1.2, i.e. is
//    not written, one that found the prior costs 0.8.
//  * PRIOR_FLAT_COST 0.8: above a typical good NCC cost (so fusion and the geometric passes
//    still see these depths as weak) and below the output threshold 1.2.
// C++ twin: reference::PlanarPriorCost (src/mvs/reference/problem_reference.cpp).
#define PRIOR_DEPTH_SCALE 5000.0f   // 1 / (2 PRIOR_SIGMA_DEPTH^2), PRIOR_SIGMA_DEPTH = 0.01
#define PRIOR_NORMAL_SCALE 32.83f   // 1 / PRIOR_SIGMA_NORMAL^2, PRIOR_SIGMA_NORMAL = 0.1745 rad
#define PRIOR_WEIGHT 0.4f
#define PRIOR_FLAT_COST 0.8f

inline float PlanarPriorCost(float cost, int flat, float w_ms, float4 K, float u, float v,
                             float4 plane, float4 prior) {
  if (!(prior.w > 0.0f)) return cost;
  if (flat) cost -= w_ms * (COST_MAX - PRIOR_FLAT_COST);
  const float depth = DepthFromPlane(K, plane, u, v);
  const float rel = (depth - prior.w) / prior.w;
  const float3 n = (float3)(plane.x, plane.y, plane.z);
  const float3 np = (float3)(prior.x, prior.y, prior.z);
  const float e = rel * rel * PRIOR_DEPTH_SCALE + fmax(1.0f - Dot3(n, np), 0.0f) * PRIOR_NORMAL_SCALE;
  const float penalty = 1.0f - PortableExp(-e);
  const float gate = fmin(fmax(cost, 0.0f) * (1.0f / PRIOR_FLAT_COST), 1.0f);
  return cost + PRIOR_WEIGHT * gate * penalty;
}

// True when the reference window is too flat to be matched at some level (C_ms = COST_MAX).
inline int FlatRefPatch(const RefPatch* patch) {
  int flat = 0;
  for (int level = 0; level < patch->scales; ++level) flat |= patch->var[level] < MIN_REF_VARIANCE;
  return flat;
}

// The aggregated cost `cost` of `plane` at (x, y) with the pixel's planar prior applied
// (PLANAR_PRIOR), else `cost` itself.
inline float PriorAdjustedCost(const Problem* pb, const RefPatch* patch, int x, int y,
                               float4 plane, float cost) {
#ifdef PLANAR_PRIOR
  return PlanarPriorCost(cost, FlatRefPatch(patch), pb->w_ms, pb->K, (float)x + 0.5f,
                         (float)y + 0.5f, plane, pb->priors[y * pb->width + x]);
#else
  (void)pb; (void)patch; (void)x; (void)y; (void)plane;
  return cost;
#endif
}

// sum_j v_j C_ag,j / weight_sum over the sources with v_j > 0, in source order, stopping as
// soon as the running value reaches `bound` (INFINITY: never). Every term is >= 0, and float
// addition and division by a positive number are monotone, so once the running value reaches
// bound the full one could only be >= bound too.
inline float WeightedSourceSum(const Problem* pb, const RefPatch* patch, int x, int y,
                               float4 plane, const float* weights, float weight_sum, float bound,
                               uint* evals) {
  const float depth = PlaneDepthForTerms(pb, x, y, plane);
  PlaneInSource storage[NUM_SOURCES];
  const PlaneInSource* views = ProjectIntoSources(pb, x, y, plane, depth, weights, storage);
  float acc = 0.0f;
  for (int j = 0; j < NUM_SOURCES; ++j) {
    if (weights[j] > 0.0f) {
      const PlaneInSource* view = ViewOf(views, j);
      const float c = pb->w_ms * SourceCost(patch, x, y, plane, pb->src_params, pb->view_info,
                                            pb->images, j, view) +
                      ExtraCost(pb, x, y, depth, view, j);
      acc += weights[j] * c;
      *evals += (uint)patch->matchable;
      if (acc / weight_sum >= bound) break;
    }
  }
  return acc / weight_sum;
}

inline float WeightedCost(const Problem* pb, const RefPatch* patch, int x, int y, float4 plane,
                          const float* weights, float weight_sum, uint* evals) {
  return PriorAdjustedCost(pb, patch, x, y, plane,
                           WeightedSourceSum(pb, patch, x, y, plane, weights, weight_sum, INFINITY, evals));
}

// WeightedCost of a candidate that only matters if it is below `bound` (refinement keeps a
// candidate only when cheaper than the current plane): the sum over the sources stops once it
// reaches bound (WeightedSourceSum), so the caller's `c < bound` decides exactly as with
// WeightedCost; the value returned then is the partial cost (>= bound), not the full one. The
// planar prior's adjusted cost is not a plain running sum, so with PLANAR_PRIOR every source
// is scored (WeightedCost).
inline float WeightedCostBelow(const Problem* pb, const RefPatch* patch, int x, int y,
                               float4 plane, const float* weights, float weight_sum, float bound,
                               uint* evals) {
#ifdef PLANAR_PRIOR
  (void)bound;
  return WeightedCost(pb, patch, x, y, plane, weights, weight_sum, evals);
#else
  return WeightedSourceSum(pb, patch, x, y, plane, weights, weight_sum, bound, evals);
#endif
}

inline bool DepthInRange(const Problem* pb, float depth) {
  return depth >= pb->depth_min && depth <= pb->depth_max;
}

#define PROBLEM_ARGS                                                                     \
  __global const float *images, int width, int height, float4 K,                        \
      __global const float *src_params, __global const int *view_info,                  \
      __global const uchar4 *boundaries, __global const float *src_depths,              \
      int geometric, float w_ms, float geom_weight, float w_pc,                         \
      float geom_max_cost, float depth_min, float depth_max,                           \
      __global const float4 *priors

#define MAKE_PROBLEM(pb)                                                                 \
  Problem pb;                                                                            \
  pb.images = images; pb.width = width; pb.height = height; pb.K = K;                   \
  pb.src_params = src_params; pb.view_info = view_info; pb.boundaries = boundaries;     \
  pb.src_depths = src_depths;                                                            \
  pb.geometric = geometric; pb.w_ms = w_ms; pb.geom_weight = geom_weight; pb.w_pc = w_pc; \
  pb.geom_max_cost = geom_max_cost;                                                      \
  pb.depth_min = depth_min; pb.depth_max = depth_max; pb.priors = priors
