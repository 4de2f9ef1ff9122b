// Scalar C++ twins of kernels/view_selection.cl (ACMH joint view selection) and of the median
// in kernels/filter.cl.
#pragma once
#include <cstdint>
#include <vector>

#include "mvs/reference/rng_reference.h"

namespace sdmvs::reference {

constexpr int kNumCandidates = 8;
constexpr float kBadMatchCost = 1.2f;     // view_selection.cl BAD_MATCH_COST
constexpr int kRuledOutBadMatches = 3;    // RULED_OUT_BAD_MATCHES: probability 0 from this many

float GoodCostThreshold(int iteration);
// cost: kNumCandidates x num_sources (row = candidate). Returns the weight sum.
float ViewWeights(const std::vector<float>& cost, const std::vector<float>& prior,
                  int num_sources, int num_draws, int iteration, RandomStream* rng,
                  std::vector<float>* weights);
std::vector<float> ViewPrior(const uint32_t* selected, int width, int height, int x, int y,
                             int num_sources);

// Median of the centre depth and its up to 20 filter neighbours (kernels/filter.cl).
float CheckerboardMedian(const std::vector<float>& values);

}  // namespace sdmvs::reference
