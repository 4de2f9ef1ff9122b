// The matching cost's inner loop alone, in five layouts (bench/sampling/sampling_ceiling.cl),
// run on a synthetic workload: bench_sampling times it to show what share of a device's fp32
// peak bilinear sampling leaves for the cost kernels, and sampling_ceiling_test.cpp beside it
// checks the layouts against the C++ twin (sampling_ceiling_reference.h).
#pragma once
#include <string>
#include <vector>

#include "cl/context.h"

namespace sdmvs {

// bench/sampling/*.cl, embedded at build time.
const ocl::KernelSources& SamplingKernelSources();

// Which kernel of sampling_ceiling.cl: today's per-pixel layout, the same reading a quad image
// (each texel's 2 x 2 neighbourhood as one float4), one float16 lane per pixel with gathered
// bilinear pairs, the same reading the quad image, or that layout with contiguous loads
// instead of gathers (the arithmetic alone; its costs are not the NCC).
enum class SamplingLayout { kPerPixel, kPerPixelQuads, kAcrossPixels, kAcrossQuads, kContiguous };

// "per_pixel", "per_pixel_quads", "across_pixels", "across_quads", "contiguous"
const char* SamplingLayoutName(SamplingLayout layout);
// Whether the layout computes the workload's cost (all but kContiguous).
bool SamplingLayoutComputesCost(SamplingLayout layout);
const std::vector<SamplingLayout>& AllSamplingLayouts();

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

// Uploads the workload's texture (reference::SamplingCeilingImage) and its quad image,
// launches `layout` once
// untimed (PoCL builds the work-group function there), then `repeats` times; costs from the
// last launch.
SamplingRun RunSamplingWorkload(ocl::ClContext& ctx, SamplingLayout layout,
                                const SamplingWorkload& workload, int repeats);

}  // namespace sdmvs
