// Scalar C++ twin of kernels/init.cl InitHypotheses (DESIGN §3.10 "Init"): one pixel's plane
// (from the previous pass's depth and normal where that depth is valid, else a random depth in
// the range and a random normal facing the camera, from the pixel's purpose-0 stream), its
// initial cost (mean of the k = min(4, #valid) smallest per-source C_ag,j) and selected views.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "mvs/reference/problem_reference.h"

namespace sdmvs::reference {

constexpr int kInitTopK = 4;  // init.cl INIT_TOP_K

struct InitResult {
  Vec4 plane;
  float cost = 0;
  uint32_t selected = 0;
  uint32_t evaluations = 0;  // added to the pixel's counter
  uint32_t sample_lanes = 0; // SampledLanes of the pixel's window (init.cl sample_lanes)
};

// Every source's unweighted terms of one pixel's hypothesis (init.cl keep_terms keeps ms).
struct SourceTerms {
  std::vector<float> ms, rp, pc;  // C_ms,j, C_rp,j (0 in photometric passes), C_pc,j
};

// init_depth / init_normal: the packed previous-pass maps (read when use_init). With `keep`,
// also every source's terms (kernels/init.cl with keep_terms).
InitResult InitHypothesis(const ProblemView& pb, int x, int y, bool use_init, const float* init_depth,
                          const float* init_normal, uint32_t rng_iteration, uint32_t seed_lo,
                          uint32_t seed_hi, uint32_t view_id, SourceTerms* keep = nullptr);

// init.cl InitCostAndViews: the mean of the k = min(kInitTopK, max(valid, 1)) smallest of c and
// the sources at or below the k-th smallest (none when valid is 0), before the planar prior.
float InitCostAndViews(const std::vector<float>& c, int valid, uint32_t* bits);

// init.cl RescoreHypotheses at one pixel: cost and selected views of `plane` under pb's
// weights from its kept C_ms,j (`ms`, num_sources values) and C_rp,j, C_pc,j computed again.
void RescoreHypothesis(const ProblemView& pb, int x, int y, const Vec4& plane, const float* ms,
                       float* cost, uint32_t* bits);

// The cost terms of init.cl keep_terms (ExportCostTerms's means over the selected sources,
// all when none is selected, in source order) from kept terms.
std::array<float, 3> MeanTermsOverSelected(const SourceTerms& terms, uint32_t bits);

}  // namespace sdmvs::reference
