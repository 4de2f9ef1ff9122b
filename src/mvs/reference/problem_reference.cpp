#include "mvs/reference/problem_reference.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mvs/reference/math_reference.h"
#include "sdmvs/seg/boundary_distances.h"
#include "mvs/depth/source_params.h"

namespace sdmvs::reference {

namespace {

const int* Info(const PackedProblem& p, int view) { return p.info.data() + view * kViewInfoStride; }

// The levels of `view` as the view table lays them out in the packed images.
Pyramid ViewPyramid(const PackedProblem& p, int view, int levels) {
  const int* info = Info(p, view);
  Pyramid pyramid;
  const size_t begin = static_cast<size_t>(info[2]);
  size_t end = begin;
  for (int l = 0; l < levels; ++l) {
    PyramidLevel level;
    level.width = info[3 * l];
    level.height = info[3 * l + 1];
    level.offset = static_cast<size_t>(info[3 * l + 2]) - begin;
    end = std::max(end, static_cast<size_t>(info[3 * l + 2]) + static_cast<size_t>(level.width) * level.height);
    pyramid.levels.push_back(level);
  }
  pyramid.data.assign(p.images.begin() + begin, p.images.begin() + end);
  return pyramid;
}

}  // namespace

const float* ProblemView::SourceParams(int j) const {
  return packed->params.data() + static_cast<size_t>(j) * kSourceParamStride;
}
const float* ProblemView::SourceDepth(int j) const {
  return packed->depths.data() + Info(*packed, j + 1)[kViewInfoExtra];
}
int ProblemView::SourceWidth(int j) const { return Info(*packed, j + 1)[0]; }
int ProblemView::SourceHeight(int j) const { return Info(*packed, j + 1)[1]; }
const float* ProblemView::Image(int view) const {
  return packed->images.data() + Info(*packed, view)[2];
}

ProblemView MakeProblemView(const PackedProblem& p, const PatchMatchOptions& o) {
  ProblemView pb;
  pb.packed = &p;
  pb.width = p.width;
  pb.height = p.height;
  pb.num_sources = p.num_sources;
  pb.K = {p.K[0], p.K[1], p.K[2], p.K[3]};
  pb.window.radius = o.window_radius;
  pb.window.step = o.window_step;
  pb.window.sigma_spatial = o.sigma_spatial;
  pb.window.sigma_color = o.sigma_color;
  // PatchMatchProgramOptions: MIN_REF_VARIANCE = max(1e-5, min_texture^2) when min_texture > 0.
  pb.window.min_ref_variance = o.min_texture > 0 ? std::max(1e-5f, o.min_texture * o.min_texture) : 1e-5f;
  pb.window.scales = o.cost_scales;
  pb.window.deformed = o.cost_patch == "deformed";
  pb.window.min_side = o.deformed_min_side;
  pb.window.paper_offset = o.deformed_offset == "paper";
  pb.window.only_crossing = o.deformed_where == "crossing";
  // PatchMatchProgramOptions: MULTISCALE_MAX_VARIANCE = multiscale_max_texture^2 when > 0.
  pb.window.multiscale_max_variance = o.multiscale_max_texture * o.multiscale_max_texture;
  for (int v = 0; v <= p.num_sources; ++v) pb.pyramids.push_back(ViewPyramid(p, v, o.cost_scales));
  for (int l = 0; l < p.boundary_levels; ++l) {
    const int w = p.boundary_width[l], h = p.boundary_height[l];
    BoundaryLevel level(static_cast<size_t>(w) * h);
    BoundaryDistances(p.labels.data() + p.boundary_offset[l], w, h, level.front().data());
    pb.boundaries.push_back(std::move(level));
  }
  pb.geometric = p.geometric;
  pb.w_ms = p.weights[0];
  pb.w_rp = p.weights[1];
  pb.w_pc = p.weights[2];
  pb.geom_max_cost = o.geom_max_cost;
  pb.depth_min = p.depth_min;
  pb.depth_max = p.depth_max;
  if (o.planar_prior) pb.prior = p.prior.data();
  return pb;
}

RefPatch BuildRefPatch(const ProblemView& pb, int x, int y) {
  return BuildRefPatch(pb.pyramids[0], pb.boundaries, x, y, pb.window);
}

float SourceCost(const ProblemView& pb, const RefPatch& patch, int x, int y, const Vec4& plane, int j) {
  return SourceCost(patch, pb.window, x, y, plane, pb.SourceParams(j), pb.pyramids[j + 1]);
}

float SourceGeometricCost(const ProblemView& pb, int x, int y, const Vec4& plane, int j) {
  return GeometricCost(pb.K, x, y, plane, pb.SourceParams(j), pb.SourceDepth(j), pb.SourceWidth(j),
                       pb.SourceHeight(j), pb.geom_max_cost);
}

float SourcePhotoConsistency(const ProblemView& pb, int x, int y, const Vec4& plane, int j) {
  const Mat3 h = PlaneHomography(pb.SourceParams(j), plane);
  const Vec3 c = ApplyHomography(h, static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
  if (!(c.z > 0.0f)) return kPhotoConsistencyCap;
  const float ls = SampleLaplacianBilinear(pb.Image(j + 1), pb.SourceWidth(j), pb.SourceHeight(j), c.x, c.y);
  const float lr = LaplacianAt(pb.Image(0), pb.width, pb.height, x, y);
  return std::fmin(std::fabs(ls - lr) * (1.0f / 255.0f), kPhotoConsistencyCap);
}

float ExtraCost(const ProblemView& pb, int x, int y, const Vec4& plane, int j) {
  float extra = 0.0f;
  if (pb.geometric) extra += pb.w_rp * SourceGeometricCost(pb, x, y, plane, j);
  if (pb.w_pc > 0.0f) extra += pb.w_pc * SourcePhotoConsistency(pb, x, y, plane, j);
  return extra;
}

float AggregatedFromTerms(const ProblemView& pb, float ms, float rp, float pc) {
  float extra = 0.0f;
  if (pb.geometric) extra += pb.w_rp * rp;
  if (pb.w_pc > 0.0f) extra += pb.w_pc * pc;
  return pb.w_ms * ms + extra;
}

float WeightedSourceSum(const ProblemView& pb, const RefPatch& patch, int x, int y, const Vec4& plane,
                        const float* weights, float weight_sum, float bound, uint32_t* evals) {
  float acc = 0.0f;
  for (int j = 0; j < pb.num_sources; ++j) {
    if (weights[j] > 0.0f) {
      const float c = pb.w_ms * SourceCost(pb, patch, x, y, plane, j) + ExtraCost(pb, x, y, plane, j);
      acc += weights[j] * c;
      *evals += Matchable(patch, pb.window.min_ref_variance) ? 1u : 0u;
      if (acc / weight_sum >= bound) break;
    }
  }
  return acc / weight_sum;
}

float WeightedCost(const ProblemView& pb, const RefPatch& patch, int x, int y, const Vec4& plane,
                   const float* weights, float weight_sum, uint32_t* evals) {
  const float sum = WeightedSourceSum(pb, patch, x, y, plane, weights, weight_sum,
                                      std::numeric_limits<float>::infinity(), evals);
  return PriorAdjustedCost(pb, patch, x, y, plane, sum);
}

float WeightedCostBelow(const ProblemView& pb, const RefPatch& patch, int x, int y, const Vec4& plane,
                        const float* weights, float weight_sum, float bound, uint32_t* evals) {
  if (pb.prior != nullptr) return WeightedCost(pb, patch, x, y, plane, weights, weight_sum, evals);
  return WeightedSourceSum(pb, patch, x, y, plane, weights, weight_sum, bound, evals);
}

bool DepthInRange(const ProblemView& pb, float depth) {
  return depth >= pb.depth_min && depth <= pb.depth_max;
}

float PlanarPriorCost(float cost, bool flat, float w_ms, const Intrinsics& K, float u, float v,
                      const Vec4& plane, const Vec4& prior) {
  if (!(prior.w > 0.0f)) return cost;
  if (flat) cost -= w_ms * (kCostMax - kPriorFlatCost);
  const float depth = DepthFromPlane(K, plane, u, v);
  const float rel = (depth - prior.w) / prior.w;
  const Vec3 n = {plane.x, plane.y, plane.z};
  const Vec3 np = {prior.x, prior.y, prior.z};
  const float e = rel * rel * kPriorDepthScale + std::fmax(1.0f - Dot(n, np), 0.0f) * kPriorNormalScale;
  const float penalty = 1.0f - PortableExp(-e);
  const float gate = std::fmin(std::fmax(cost, 0.0f) * (1.0f / kPriorFlatCost), 1.0f);
  return cost + kPriorWeight * gate * penalty;
}

bool FlatRefPatch(const ProblemView& pb, const RefPatch& patch) {
  bool flat = false;
  for (const RefPatchLevel& level : patch) {
    flat |= level.var < pb.window.min_ref_variance;
  }
  return flat;
}

float PriorAdjustedCost(const ProblemView& pb, const RefPatch& patch, int x, int y,
                        const Vec4& plane, float cost) {
  if (pb.prior == nullptr) return cost;
  const float* p = pb.prior + 4 * (static_cast<size_t>(y) * pb.width + x);
  return PlanarPriorCost(cost, FlatRefPatch(pb, patch), pb.w_ms, pb.K, static_cast<float>(x) + 0.5f,
                         static_cast<float>(y) + 0.5f, plane, Vec4{p[0], p[1], p[2], p[3]});
}

}  // namespace sdmvs::reference
