// Host side of PatchMatch: the kernels' program options and the domain kernel's binding (shared
// with the benches and tests), the device-memory estimate, and Run: pack the problem
// (problem_packing.h), run the pass schedule on the OpenCL steps (patch_match_kernels.h) and
// return the maps (DESIGN §3, §3.1, §3.10).
#include "sdmvs/mvs/patch_match.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>

#include "cl/context.h"
#include "mvs/patch_match_kernels.h"
#include "mvs/patch_match_programs.h"
#include "mvs/patch_match_steps.h"
#include "mvs/problem_packing.h"

namespace sdmvs {

namespace {

std::string FloatLiteral(float value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.9ef", static_cast<double>(value));
  return buffer;
}

size_t RoundUp(size_t value, size_t multiple) { return (value + multiple - 1) / multiple * multiple; }

}  // namespace

std::string PatchMatchProgramOptions(const PatchMatchOptions& options, int num_sources) {
  std::ostringstream s;
  s << "-cl-std=CL1.2 -DNUM_SOURCES=" << num_sources
    << " -DNUM_VIEW_SAMPLES=" << options.num_view_samples
    << " -DWINDOW_RADIUS=" << options.window_radius << " -DWINDOW_STEP=" << options.window_step
    << " -DSIGMA_SPATIAL=" << FloatLiteral(options.sigma_spatial)
    << " -DSIGMA_COLOR=" << FloatLiteral(options.sigma_color)
    << " -DCOST_SCALES=" << options.cost_scales;
  if (options.cost_patch == "deformed") s << " -DCOST_PATCH_DEFORMED";
  if (options.refine == "none") s << " -DREFINE_NONE";
  if (options.refine == "gipuma") s << " -DREFINE_GIPUMA";
  if (options.refine == "spherical") s << " -DREFINE_SPHERICAL";
  if (options.min_texture > 0) {
    s << " -DMIN_REF_VARIANCE=" << FloatLiteral(std::max(1e-5f, options.min_texture * options.min_texture));
  }
  return s.str();
}

std::string DomainProgramOptions(const PatchMatchOptions& options, const std::string& device_type) {
  std::string s = std::string("-cl-std=CL1.2 ") +
                  (options.propagation == "deformed" ? "-DPROPAGATION_DEFORMED" : "-DPROPAGATION_ACMMP") +
                  " -DPROP_SCALES=" + std::to_string(options.prop_scales) +
                  " -DPROP_PATCH_SIDE=47 -DDOMAIN_TILE=" + std::to_string(kDomainTile) +
                  " -DDOMAIN_CHUNK=" + std::to_string(kDomainChunk);
  const bool serial = options.domain_search == "serial" ||
                      (options.domain_search == "auto" && device_type == "cpu");
  if (serial) s += " -DDOMAIN_SEARCH_SERIAL";
  return s;
}

std::string CorrectlyRoundedOption(const cl::Device& device) {
  try {
    const cl_device_fp_config config = device.getInfo<CL_DEVICE_SINGLE_FP_CONFIG>();
    return (config & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT) ? " -cl-fp32-correctly-rounded-divide-sqrt" : "";
  } catch (const cl::Error&) {
    return "";
  }
}

void SetDomainKernelArgs(cl::Kernel& kernel, const cl::Buffer& costs, int width, int height,
                         const cl::Buffer& labels, const cl::Buffer& boundaries,
                         const std::array<int, 3>& level_width, const std::array<int, 3>& level_height,
                         const std::array<int, 3>& level_offset, const cl::Buffer& winners) {
  kernel.setArg(0, costs);
  kernel.setArg(1, width);
  kernel.setArg(2, height);
  kernel.setArg(3, labels);
  kernel.setArg(4, boundaries);
  kernel.setArg(5, cl_int4{{level_width[0], level_width[1], level_width[2], 0}});
  kernel.setArg(6, cl_int4{{level_height[0], level_height[1], level_height[2], 0}});
  kernel.setArg(7, cl_int4{{level_offset[0], level_offset[1], level_offset[2], 0}});
  kernel.setArg(9, winners);
}

cl::NDRange DomainGlobalSize(int width, int height) {
  return cl::NDRange(RoundUp((width + 1) / 2, kDomainTile), height);
}

cl::NDRange DomainLocalSize() { return cl::NDRange(kDomainTile, 1); }

struct PatchMatch::Impl {
  PatchMatchOptions options;
  ocl::ClContext context;
  uint64_t peak_bytes = 0;

  Impl(const DeviceInfo& device, const PatchMatchOptions& opts) : options(opts), context(device) {}
};

PatchMatch::PatchMatch(const DeviceInfo& device, const PatchMatchOptions& options)
    : impl_(std::make_unique<Impl>(device, options)) {
  options.Check();
}

PatchMatch::~PatchMatch() = default;

const DeviceInfo& PatchMatch::device() const { return impl_->context.info(); }
uint64_t PatchMatch::peak_device_bytes() const { return impl_->peak_bytes; }

uint64_t PatchMatch::EstimateDeviceBytes(int width, int height, int num_sources,
                                         const PatchMatchOptions& options) {
  const uint64_t n = static_cast<uint64_t>(width) * height;
  const double pyramid = options.cost_scales == 1 ? 1.0 : options.cost_scales == 2 ? 1.25 : 1.3125;
  const uint64_t images = static_cast<uint64_t>(n * (1 + num_sources) * pyramid) * sizeof(float);
  const uint64_t hypotheses = n * (4 + 1 + 1 + 1 + 8) * sizeof(float);  // plane, cost, views, count, winners
  const uint64_t masks = BoundaryLevels(options) > 0 ? n * 2 + static_cast<uint64_t>(n * 1.3125) * 4 : 0;
  const uint64_t source_depths = n * num_sources * sizeof(float);
  const uint64_t init_and_outputs = n * (4 + 5) * sizeof(float);
  return images + hypotheses + masks + source_depths + init_and_outputs;
}

PatchMatchOutput PatchMatch::Run(const PatchMatchInput& in) {
  const auto start = std::chrono::steady_clock::now();
  const PackedProblem problem = PackProblem(in, impl_->options);
  KernelSteps steps(impl_->context, impl_->options, problem);
  impl_->peak_bytes = std::max(impl_->peak_bytes, impl_->context.peak_bytes_allocated());
  PatchMatchOutput out;
  RunPatchMatchSchedule(steps, problem, impl_->options, in.em_pixels, &out);
  out.device_bytes = steps.device_bytes();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace sdmvs
