// Host side of PatchMatch: the kernels' program options and the domain kernel's binding (shared
// with the benches and tests), the device-memory plan (PatchMatchBuffers, which the OpenCL
// steps allocate from), and Run: pack the problem
// (problem_packing.h), run the pass schedule on the OpenCL steps (patch_match_kernels.h) and
// return the maps (DESIGN §3, §3.1, §3.10).
#include "sdmvs/mvs/depth/patch_match.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>

#include "cl/context.h"
#include "mvs/depth/patch_match_kernels.h"
#include "mvs/depth/patch_match_programs.h"
#include "mvs/depth/patch_match_steps.h"
#include "mvs/depth/problem_packing.h"
#include "mvs/depth/pyramid.h"
#include "mvs/reference/cost_reference.h"
#include "mvs/depth/source_params.h"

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
  if (options.cost_patch == "deformed") {
    s << " -DCOST_PATCH_DEFORMED -DDEFORMED_MIN_SIDE=" << FloatLiteral(options.deformed_min_side);
    if (options.deformed_offset == "paper") s << " -DDEFORMED_OFFSET_PAPER";
    if (options.deformed_where == "crossing") s << " -DDEFORM_ONLY_CROSSING";
  }
  if (options.cost_scales > 1 && options.multiscale_max_texture > 0) {
    s << " -DMULTISCALE_MAX_VARIANCE="
      << FloatLiteral(options.multiscale_max_texture * options.multiscale_max_texture);
  }
  if (options.refine == "none") s << " -DREFINE_NONE";
  if (options.refine == "gipuma") s << " -DREFINE_GIPUMA";
  if (options.refine == "spherical") s << " -DREFINE_SPHERICAL";
  if (options.planar_prior) s << " -DPLANAR_PRIOR";
  if (options.SkipsUnmatchedPixels()) s << " -DSKIP_UNMATCHED";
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
  if (options.SkipsUnmatchedPixels()) s += " -DSKIP_UNMATCHED";
  return s;
}

std::string CacheHintOption(const std::string& device_type) {
  return device_type == "cpu" ? " -DCACHE_HINTS" : "";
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
                         const std::array<int, 3>& level_offset, const cl::Buffer& winners,
                         const cl::Buffer& evaluations) {
  kernel.setArg(0, costs);
  kernel.setArg(1, width);
  kernel.setArg(2, height);
  kernel.setArg(3, labels);
  kernel.setArg(4, boundaries);
  kernel.setArg(5, cl_int4{{level_width[0], level_width[1], level_width[2], 0}});
  kernel.setArg(6, cl_int4{{level_height[0], level_height[1], level_height[2], 0}});
  kernel.setArg(7, cl_int4{{level_offset[0], level_offset[1], level_offset[2], 0}});
  kernel.setArg(9, winners);
  kernel.setArg(10, evaluations);
}

cl::NDRange DomainGlobalSize(int width, int height) {
  return cl::NDRange(RoundUp((width + 1) / 2, kDomainTile), height);
}

cl::NDRange DomainLocalSize() { return cl::NDRange(kDomainTile, 1); }

struct PatchMatch::Impl {
  PatchMatchOptions options;
  DeviceMemoryBudget budget;
  ocl::ClContext context;
  uint64_t peak_bytes = 0;

  Impl(const DeviceInfo& device, const PatchMatchOptions& opts, const DeviceMemoryBudget& b)
      : options(opts), budget(b), context(device) {}
};

PatchMatch::PatchMatch(const DeviceInfo& device, const PatchMatchOptions& options,
                       const DeviceMemoryBudget& budget)
    : impl_(std::make_unique<Impl>(device, options, budget)) {
  options.Check();
}

PatchMatch::~PatchMatch() = default;

const DeviceInfo& PatchMatch::device() const { return impl_->context.info(); }
uint64_t PatchMatch::peak_device_bytes() const { return impl_->peak_bytes; }

PatchMatchPassShape PatchMatchPassShape::For(int width, int height,
                                             const std::vector<std::array<int, 2>>& sources,
                                             int pass, const PatchMatchOptions& options,
                                             const DeviceMemoryBudget& budget) {
  PatchMatchPassShape shape;
  shape.width = width;
  shape.height = height;
  shape.sources = sources;
  shape.geometric = options.IsGeometricPass(pass);
  // The planar prior's second photometric run starts from the first one.
  shape.use_init = pass > 0 || options.planar_prior;
  shape.em_step = shape.geometric && options.em == "on";
  shape.keep_source_costs = shape.em_step;
  shape.FitToBudget(options, budget);
  return shape;
}

void PatchMatchPassShape::FitToBudget(const PatchMatchOptions& options,
                                      const DeviceMemoryBudget& budget) {
  if (!keep_source_costs) return;
  const PatchMatchBuffers kept = PatchMatchBuffers::For(*this, options);
  if (kept.Total() > budget.total || kept.Largest() > budget.largest_buffer) {
    keep_source_costs = false;
  }
}

PatchMatchBuffers PatchMatchBuffers::For(const PatchMatchPassShape& shape,
                                         const PatchMatchOptions& options) {
  const uint64_t n = static_cast<uint64_t>(shape.width) * shape.height;
  const uint64_t num_sources = shape.sources.size();
  const int levels = options.cost_scales;
  uint64_t image_floats = PyramidFloats(shape.width, shape.height, levels);
  uint64_t depth_floats = 0;
  for (const auto& size : shape.sources) {
    image_floats += PyramidFloats(size[0], size[1], levels);
    if (shape.geometric) depth_floats += static_cast<uint64_t>(size[0]) * size[1];
  }
  const int boundary_levels = BoundaryLevels(options);
  const uint64_t label_count =
      boundary_levels > 0
          ? PyramidFloats(shape.width, shape.height, std::max(boundary_levels, options.prop_scales))
          : 1;
  // + 1: the finite tail float that keeps SampleCorner8's paired right-neighbour read of the
  // last pixel inside the buffer (kernels/common.cl).
  image_floats += 1;
  PatchMatchBuffers b;
  b.images = image_floats * sizeof(float);
  b.params = num_sources * kSourceParamStride * sizeof(float);
  b.info = (1 + num_sources) * kViewInfoStride * sizeof(int);
  b.depths = std::max<uint64_t>(depth_floats, 1) * sizeof(float);
  b.planes = n * sizeof(cl_float4);
  b.costs = n * sizeof(float);
  b.selected = n * sizeof(cl_uint);
  b.evals = n * sizeof(cl_uint);
  b.sample_lanes = n * sizeof(cl_ushort);
  b.winners = 8 * n * sizeof(cl_int);
  b.labels = label_count * sizeof(cl_ushort);
  b.boundaries = label_count * sizeof(cl_uchar4);
  b.init_depth = (shape.use_init ? n : 1) * sizeof(float);
  b.init_normal = (shape.use_init ? 3 * n : 3) * sizeof(float);
  b.out_depth = n * sizeof(float);
  b.out_normal = 3 * n * sizeof(float);
  b.out_cost = n * sizeof(float);
  b.terms = shape.em_step ? 3 * n * sizeof(float) : 0;
  b.source_costs = shape.keep_source_costs ? num_sources * n * sizeof(float) : 0;
  b.prior = (options.planar_prior ? 4 * n : 4) * sizeof(float);
  return b;
}

uint64_t PatchMatchBuffers::Total() const {
  return images + params + info + depths + planes + costs + selected + evals +
         sample_lanes + winners + labels + boundaries + init_depth + init_normal + out_depth + out_normal +
         out_cost + terms + source_costs + prior;
}

uint64_t PatchMatchBuffers::Largest() const {
  return std::max({images, params, info, depths, planes, costs, selected, evals,
                   sample_lanes, winners, labels, boundaries, init_depth, init_normal, out_depth, out_normal,
                   out_cost, terms, source_costs, prior});
}

std::string PatchMatchBuffers::Describe() const {
  const auto mib = [](uint64_t bytes) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.1f", static_cast<double>(bytes) / (1024.0 * 1024.0));
    return std::string(text);
  };
  std::string text = "image pyramids " + mib(images);
  text += ", hypotheses and costs " + mib(planes + costs + selected + evals + sample_lanes + winners);
  if (depths > sizeof(float)) text += ", source depth maps " + mib(depths);
  if (init_depth > sizeof(float)) text += ", previous pass " + mib(init_depth + init_normal);
  if (labels > sizeof(cl_ushort)) text += ", labels and boundaries " + mib(labels + boundaries);
  text += ", outputs " + mib(out_depth + out_normal + out_cost);
  if (terms + source_costs > 0) text += ", EM terms " + mib(terms + source_costs);
  if (prior > 4 * sizeof(float)) text += ", planar prior " + mib(prior);
  return text + " MiB";
}

uint64_t PatchMatch::EstimateDeviceBytes(int width, int height, int num_sources,
                                         const PatchMatchOptions& options) {
  const std::vector<std::array<int, 2>> sources(num_sources, {width, height});
  uint64_t largest = 0;
  // With geom_parts baseline, either kind can be the larger.
  for (const int pass : {0, options.NumPhotometricPasses()}) {
    const PatchMatchOptions o = options.ForPass(options.IsGeometricPass(pass));
    largest = std::max(
        largest, PatchMatchBuffers::For(PatchMatchPassShape::For(width, height, sources, pass, o), o).Total());
  }
  return largest;
}

double CostFlopsPerSample(const PatchMatchOptions& options) {
  const int per_axis = (2 * options.window_radius) / options.window_step + 1;
  return 40.0 + 90.0 / reference::WindowSampleLanes(per_axis * per_axis);
}

PatchMatchOutput PatchMatch::Run(const PatchMatchInput& in) {
  const auto start = std::chrono::steady_clock::now();
  ocl::ClContext& ctx = impl_->context;
  ctx.TakeKernelTimes();  // the per-kernel times of out.kernels are this pass's alone
  const PatchMatchOptions options = impl_->options.ForPass(in.geometric);
  PackedProblem problem = PackProblem(in, options);
  PatchMatchPassShape shape = KernelSteps::PassShape(problem);
  shape.FitToBudget(options, impl_->budget);
  problem.keep_source_costs = shape.keep_source_costs;
  PatchMatchOutput out;
  {
    KernelSteps steps(ctx, options, problem);
    RunPatchMatchSchedule(steps, problem, options, in.em_pixels, &out);
    // Everything this pass holds is still allocated here (released with the steps).
    out.device_bytes = steps.device_bytes();
    impl_->peak_bytes = std::max(impl_->peak_bytes, ctx.peak_bytes_allocated());
  }
  for (const auto& [name, t] : ctx.TakeKernelTimes()) out.kernels[name] = {t.launches, t.seconds};
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace sdmvs
