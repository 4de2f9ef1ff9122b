// Scalar C++ twins of kernels/view_selection.cl (ACMH joint view selection) and of the ACMMP
// domain search in kernels/propagate.cl.
#pragma once
#include <cstdint>
#include <vector>

#include "mvs/reference/rng_reference.h"

namespace sdmvs::reference {

constexpr int kNumCandidates = 8;

float GoodCostThreshold(int iteration);
// cost: kNumCandidates x num_sources (row = candidate). Returns the weight sum.
float ViewWeights(const std::vector<float>& cost, const std::vector<float>& prior,
                  int num_sources, int num_draws, int iteration, RandomStream* rng,
                  std::vector<float>* weights);
std::vector<float> ViewPrior(const uint32_t* selected, int width, int height, int x, int y,
                             int num_sources);

// ACMMP's fixed domains: 0..3 near V-shapes (up, down, left, right), 4..7 far strips.
int AcmmpDomainSize(int domain);
void AcmmpDomainOffset(int domain, int k, int* dx, int* dy);
// Pixel index of the lowest-cost in-image candidate, or -1.
int AcmmpDomainArgmin(const float* costs, int width, int height, int x, int y, int domain);

// Median of the centre depth and its up to 20 filter neighbours (kernels/filter.cl).
float CheckerboardMedian(const std::vector<float>& values);

}  // namespace sdmvs::reference
