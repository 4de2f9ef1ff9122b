// Scalar C++ twin of bench/sampling/sampling_ceiling.cl: the synthetic matching-cost workload that
// bench_sampling times in three layouts. The sample positions and bilinear values are computed
// with the kernel's float operations (std::fma where it uses fma), so they are the same bits;
// the NCC sums are in double, so a kernel total differs from the twin only by its float
// summation (bounded in sampling_ceiling_test.cpp).
#pragma once
#include <cstdint>
#include <vector>

namespace sdmvs::reference {

// Floats after the last pixel of a sampling image: the contiguous layout reads up to 31
// floats past the last bilinear pair.
constexpr int kSamplingImagePadding = 32;
// Pixels between the output region and the image border (the 11 x 11 reference window).
constexpr int kSamplingMargin = 8;

// A smooth texture with fine noise (gray levels 0..255) of width x height pixels, row-major,
// followed by kSamplingImagePadding zeros. Deterministic in `seed`.
std::vector<float> SamplingCeilingImage(int width, int height, uint32_t seed);

// The quad image of `image` (width x height, as above): 4 floats per pixel i, image[i],
// [i + 1], [i + width], [i + width + 1], zeros where a corner is past the image's last row
// (never read: the sampler keeps x0 <= width - 2 and y0 <= height - 2).
std::vector<float> SamplingQuadImage(const std::vector<float>& image, int width, int height);

// The kernel's per-pixel output at image pixel (x, y): the sum over num_hypotheses x
// num_warps evaluations of clamp(1 - NCC, 0, 2).
double SamplingCeilingCost(const std::vector<float>& image, int width, int height, int x, int y,
                           int num_hypotheses, int num_warps);

}  // namespace sdmvs::reference
