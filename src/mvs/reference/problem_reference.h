// Scalar C++ twin of kernels/problem.cl: the packed problem as the kernels see it (the view
// table's pyramids, source camera blocks, source depth maps and the reference's
// boundary distances), the extra cost terms C_rp and C_pc of §3.5, the weighted multi-view cost
// of one plane and the depth-range test. Same float operations in the same order as the
// kernels.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "mvs/depth/problem_packing.h"
#include "mvs/depth/pyramid.h"
#include "mvs/reference/cost_reference.h"
#include "mvs/reference/geometry_reference.h"
#include "sdmvs/mvs/depth/patch_match_options.h"

namespace sdmvs::reference {

constexpr float kPhotoConsistencyCap = 2.0f;  // problem.cl PHOTO_CONSISTENCY_CAP

using BoundaryLevel = std::vector<std::array<uint8_t, 4>>;  // (d_l, d_r, d_u, d_d) per pixel

// Twin of problem.cl's Problem, built from a PackedProblem (which must outlive it).
struct ProblemView {
  const PackedProblem* packed = nullptr;
  int width = 0, height = 0;  // reference, level 0
  int num_sources = 0;
  Intrinsics K;
  WindowParams window;                 // the cost.cl -D values of the options
  std::vector<Pyramid> pyramids;       // [0] reference, [1 + j] source j, read from the view table
  std::vector<BoundaryLevel> boundaries;  // reference, every boundary level (boundary.cl twin)
  bool geometric = false;
  float w_ms = 1, w_rp = 0, w_pc = 0;  // current weights (geom_weight is w_rp)
  float geom_max_cost = 3;             // pixels
  float depth_min = 0, depth_max = 0;
  // PLANAR_PRIOR (options.planar_prior): per pixel (nx, ny, nz, depth), else nullptr.
  const float* prior = nullptr;

  const float* SourceParams(int j) const;     // kSourceParamStride floats of source j
  const float* SourceDepth(int j) const;      // source j's depth map (geometric passes)
  int SourceWidth(int j) const;               // level 0
  int SourceHeight(int j) const;
  const float* Image(int view) const;         // level-0 image of view (0 = reference)
};

ProblemView MakeProblemView(const PackedProblem& packed, const PatchMatchOptions& options);

// cost.cl BuildRefPatch for the reference at (x, y).
RefPatch BuildRefPatch(const ProblemView& pb, int x, int y);
// cost.cl SourceCost (C_ms) of `plane` against source j.
float SourceCost(const ProblemView& pb, const RefPatch& patch, int x, int y, const Vec4& plane, int j);
// C_rp: cost.cl GeometricCost through source j's depth map.
float SourceGeometricCost(const ProblemView& pb, int x, int y, const Vec4& plane, int j);
// C_pc: truncated Laplacian difference at the window centre against source j.
float SourcePhotoConsistency(const ProblemView& pb, int x, int y, const Vec4& plane, int j);
// w_rp C_rp (geometric passes) + w_pc C_pc (w_pc > 0).
float ExtraCost(const ProblemView& pb, int x, int y, const Vec4& plane, int j);
// problem.cl AggregatedFromTerms: w_ms C_ms,j + ExtraCost's sum of the given unweighted terms.
float AggregatedFromTerms(const ProblemView& pb, float ms, float rp, float pc);
// problem.cl WeightedSourceSum: sum_j v_j (w_ms C_ms,j + extra_j) / weight_sum over the
// sources with v_j > 0, stopping once the running value reaches bound (infinity: never).
float WeightedSourceSum(const ProblemView& pb, const RefPatch& patch, int x, int y, const Vec4& plane,
                        const float* weights, float weight_sum, float bound, uint32_t* evals);
// WeightedSourceSum to the end, through the planar prior when there is one.
float WeightedCost(const ProblemView& pb, const RefPatch& patch, int x, int y, const Vec4& plane,
                   const float* weights, float weight_sum, uint32_t* evals);
// problem.cl WeightedCostBelow: WeightedCost, but the sum over the sources stops once
// acc / weight_sum >= bound (then the partial cost, >= bound, is returned), so `c < bound`
// decides as with WeightedCost; with the planar prior every source is scored.
float WeightedCostBelow(const ProblemView& pb, const RefPatch& patch, int x, int y, const Vec4& plane,
                        const float* weights, float weight_sum, float bound, uint32_t* evals);
bool DepthInRange(const ProblemView& pb, float depth);

// problem.cl PlanarPriorCost: `cost` with the planar prior (n_p, d_p) = prior applied at the
// pixel centre (u, v); `flat`: the reference window is too flat to match. Same constants.
constexpr float kPriorDepthScale = 5000.0f;  // problem.cl PRIOR_DEPTH_SCALE
constexpr float kPriorNormalScale = 32.83f;  // PRIOR_NORMAL_SCALE
constexpr float kPriorWeight = 0.4f;         // PRIOR_WEIGHT
constexpr float kPriorFlatCost = 0.8f;       // PRIOR_FLAT_COST
float PlanarPriorCost(float cost, bool flat, float w_ms, const Intrinsics& K, float u, float v,
                      const Vec4& plane, const Vec4& prior);
// problem.cl FlatRefPatch.
bool FlatRefPatch(const ProblemView& pb, const RefPatch& patch);
// problem.cl PriorAdjustedCost: PlanarPriorCost with the pixel's prior, or `cost` without.
float PriorAdjustedCost(const ProblemView& pb, const RefPatch& patch, int x, int y,
                        const Vec4& plane, float cost);

}  // namespace sdmvs::reference
