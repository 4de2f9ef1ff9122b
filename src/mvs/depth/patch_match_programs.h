// Program options of the PatchMatch kernels, shared by the host driver and the kernel tests.
#pragma once
#include <array>
#include <string>

#include "cl/context.h"

#include "sdmvs/mvs/depth/patch_match_options.h"

namespace sdmvs {

constexpr int kDomainTile = 32;     // pixels per work-group of the load-balanced domain search
constexpr int kDomainChunk = 1024;  // (pixel, domain, candidate) triples per reduction round

// -D options of the PatchMatch program (common.cl ... filter.cl) for num_sources sources.
std::string PatchMatchProgramOptions(const PatchMatchOptions& options, int num_sources);

// -D options of kernels/domains.cl for these options; `device_type` ("cpu", "gpu", ...)
// resolves domain_search auto.
std::string DomainProgramOptions(const PatchMatchOptions& options, const std::string& device_type);

// " -cl-fp32-correctly-rounded-divide-sqrt" when `device` reports CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT,
// else "": OpenCL lets single-precision division and sqrt be off by up to 2.5 and 3 ulps, and
// with the flag they round like the host's (and every other such device's).
std::string CorrectlyRoundedOption(const cl::Device& device);

// " -DCACHE_HINTS" for a CPU device (`device_type` "cpu"), else "": kernels/problem.cl then
// prefetches the lines its one-pixel reads will need; values do not change.
std::string CacheHintOption(const std::string& device_type);

// Binds the arguments of kernels/domains.cl DomainArgmin except the colour (argument 8):
// level-0 costs and labels, the boundary distances of up to 3 levels (per-level width, height
// and offset into `boundaries`), the winners buffer (8 ints per pixel) and the evaluation
// counters (1 uint per pixel; read only by a program built with SKIP_UNMATCHED).
void SetDomainKernelArgs(cl::Kernel& kernel, const cl::Buffer& costs, int width, int height,
                         const cl::Buffer& labels, const cl::Buffer& boundaries,
                         const std::array<int, 3>& level_width, const std::array<int, 3>& level_height,
                         const std::array<int, 3>& level_offset, const cl::Buffer& winners,
                         const cl::Buffer& evaluations);

// Launch geometry of DomainArgmin for a width x height image (one colour per launch).
cl::NDRange DomainGlobalSize(int width, int height);
cl::NDRange DomainLocalSize();

}  // namespace sdmvs
