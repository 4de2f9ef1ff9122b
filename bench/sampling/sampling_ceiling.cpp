#include "sampling/sampling_ceiling.h"

#include <algorithm>
#include <chrono>
#include <limits>

#include "sampling/sampling_ceiling_reference.h"
#include "sdmvs/core/error.h"

namespace sdmvs {

const char* SamplingLayoutName(SamplingLayout layout) {
  switch (layout) {
    case SamplingLayout::kPerPixel: return "per_pixel";
    case SamplingLayout::kPerPixelQuads: return "per_pixel_quads";
    case SamplingLayout::kAcrossPixels: return "across_pixels";
    case SamplingLayout::kAcrossQuads: return "across_quads";
    case SamplingLayout::kContiguous: return "contiguous";
  }
  return "?";
}

bool SamplingLayoutComputesCost(SamplingLayout layout) { return layout != SamplingLayout::kContiguous; }

const std::vector<SamplingLayout>& AllSamplingLayouts() {
  static const std::vector<SamplingLayout> layouts = {
      SamplingLayout::kPerPixel, SamplingLayout::kPerPixelQuads, SamplingLayout::kAcrossPixels,
      SamplingLayout::kAcrossQuads, SamplingLayout::kContiguous};
  return layouts;
}

namespace {

const char* KernelName(SamplingLayout layout) {
  switch (layout) {
    case SamplingLayout::kPerPixel: return "SamplingPerPixel";
    case SamplingLayout::kPerPixelQuads: return "SamplingPerPixelQuads";
    case SamplingLayout::kAcrossPixels: return "SamplingAcrossPixels";
    case SamplingLayout::kAcrossQuads: return "SamplingAcrossQuads";
    case SamplingLayout::kContiguous: return "SamplingContiguous";
  }
  return "?";
}

bool PerPixel(SamplingLayout layout) {
  return layout == SamplingLayout::kPerPixel || layout == SamplingLayout::kPerPixelQuads;
}

}  // namespace

void SamplingWorkload::Check() const {
  Require(width >= 16 && width % 16 == 0, "sampling workload: --width must be a positive multiple of 16");
  Require(height >= 1, "sampling workload: --height must be >= 1");
  Require(num_hypotheses >= 1, "sampling workload: --hypotheses must be >= 1");
  Require(num_warps >= 1, "sampling workload: --warps must be >= 1");
  Require(static_cast<double>(image_width()) * image_height() < 1 << 28,
          "sampling workload: --width x --height too large");
}

int SamplingWorkload::image_width() const { return width + 2 * reference::kSamplingMargin; }
int SamplingWorkload::image_height() const { return height + 2 * reference::kSamplingMargin; }

double SamplingWorkload::samples() const {
  return static_cast<double>(width) * height * num_hypotheses * num_warps * 36.0;
}

SamplingRun RunSamplingWorkload(ocl::ClContext& ctx, SamplingLayout layout,
                                const SamplingWorkload& workload, int repeats) {
  workload.Check();
  const int iw = workload.image_width(), ih = workload.image_height();
  const std::vector<float> image = reference::SamplingCeilingImage(iw, ih, workload.seed);
  const std::vector<float> quads = reference::SamplingQuadImage(image, iw, ih);
  const std::string kernel_name = KernelName(layout);
  cl::Program& program = ctx.Program({"common.cl", "sampling_ceiling.cl"}, "-cl-std=CL1.2",
                                     SamplingKernelSources());
  cl::Kernel kernel = ctx.Kernel(program, kernel_name);
  const size_t pixels = static_cast<size_t>(workload.width) * workload.height;
  cl::Buffer d_image = ctx.Allocate(image.size() * sizeof(float), "sampling-workload image", CL_MEM_READ_ONLY);
  cl::Buffer d_quads = ctx.Allocate(quads.size() * sizeof(float), "sampling-workload quad image", CL_MEM_READ_ONLY);
  cl::Buffer d_out = ctx.Allocate(pixels * sizeof(float), "sampling-workload costs");
  SamplingRun run;
  run.costs.resize(pixels);
  try {
    ctx.queue().enqueueWriteBuffer(d_image, CL_TRUE, 0, image.size() * sizeof(float), image.data());
    ctx.queue().enqueueWriteBuffer(d_quads, CL_TRUE, 0, quads.size() * sizeof(float), quads.data());
    kernel.setArg(0, d_image);
    kernel.setArg(1, d_quads);
    kernel.setArg(2, cl_int(iw));
    kernel.setArg(3, cl_int(ih));
    kernel.setArg(4, cl_int2{{reference::kSamplingMargin, reference::kSamplingMargin}});
    kernel.setArg(5, cl_int(workload.num_hypotheses));
    kernel.setArg(6, cl_int(workload.num_warps));
    kernel.setArg(7, d_out);
  } catch (const cl::Error& e) {
    ctx.Fail(e, "sampling-workload upload and arguments");
  }
  const cl::NDRange global(PerPixel(layout) ? workload.width : workload.width / 16, workload.height);
  auto launch = [&] {
    const auto start = std::chrono::steady_clock::now();
    ctx.Launch(kernel, global, cl::NullRange);
    ctx.Finish(std::string("kernel ") + kernel_name);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  launch();
  run.seconds = std::numeric_limits<double>::infinity();
  for (int r = 0; r < std::max(repeats, 1); ++r) run.seconds = std::min(run.seconds, launch());
  try {
    ctx.queue().enqueueReadBuffer(d_out, CL_TRUE, 0, pixels * sizeof(float), run.costs.data());
  } catch (const cl::Error& e) {
    ctx.Fail(e, "sampling-workload read-back");
  }
  ctx.Release((image.size() + quads.size() + pixels) * sizeof(float));
  return run;
}

}  // namespace sdmvs
