// Scalar C++ twin of kernels/init.cl InitHypotheses (DESIGN §3.10 "Init"): one pixel's plane
// (from the previous pass's depth and normal where that depth is valid, else a random depth in
// the range and a random normal facing the camera, from the pixel's purpose-0 stream), its
// initial cost (mean of the k = min(4, #valid) smallest per-source C_ag,j) and selected views.
#pragma once
#include <cstdint>

#include "mvs/reference/problem_reference.h"

namespace sdmvs::reference {

constexpr int kInitTopK = 4;  // init.cl INIT_TOP_K

struct InitResult {
  Vec4 plane;
  float cost = 0;
  uint32_t selected = 0;
  uint32_t evaluations = 0;  // added to the pixel's counter
};

// init_depth / init_normal: the packed previous-pass maps (read when use_init).
InitResult InitHypothesis(const ProblemView& pb, int x, int y, bool use_init, const float* init_depth,
                          const float* init_normal, uint32_t rng_iteration, uint32_t seed_lo,
                          uint32_t seed_hi, uint32_t view_id);

}  // namespace sdmvs::reference
