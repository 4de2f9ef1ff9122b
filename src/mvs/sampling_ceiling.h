// The matching cost's inner loop alone, in three layouts (kernels/sampling_ceiling.cl), run
// on a synthetic workload: bench_sampling times it to show what share of a device's fp32 peak
// bilinear sampling leaves for the cost kernels (issue 7), and
// tests/kernels/sampling_ceiling_test.cpp checks the layouts against the C++ twin
// (mvs/reference/sampling_ceiling_reference.h).
#pragma once
#include <string>
#include <vector>

#include "cl/context.h"

namespace sdmvs {

// Which kernel of sampling_ceiling.cl: today's per-pixel layout, one float16 lane per pixel
// with gathered bilinear pairs, or that layout with contiguous loads instead of gathers (the
// arithmetic alone; its costs are not the NCC).
enum class SamplingLayout { kPerPixel, kAcrossPixels, kContiguous };

const char* SamplingLayoutName(SamplingLayout layout);  // "per_pixel", "across_pixels", "contiguous"

struct SamplingWorkload {
  int width = 576;           // output pixels per row; a multiple of 16
  int height = 400;          // output rows
  int num_hypotheses = 9;    // planes per pixel (8 propagated + the current one)
  int num_warps = 8;         // homographies per plane (sources)
  unsigned seed = 1;         // of the texture
  void Check() const;        // throws Error naming the field
  int image_width() const;   // the image around the output region (kSamplingMargin each side)
  int image_height() const;
  // Window samples of one run: pixels x hypotheses x warps x 36.
  double samples() const;
};

struct SamplingRun {
  std::vector<float> costs;  // per output pixel, row-major (width x height)
  double seconds = 0;        // the fastest of the timed launches
};

// Uploads the workload's texture (reference::SamplingCeilingImage), launches `layout` once
// untimed (PoCL builds the work-group function there), then `repeats` times; costs from the
// last launch.
SamplingRun RunSamplingWorkload(ocl::ClContext& ctx, SamplingLayout layout,
                                const SamplingWorkload& workload, int repeats);

}  // namespace sdmvs
