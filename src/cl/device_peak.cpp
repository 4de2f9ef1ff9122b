// MeasurePeakGflops: the attainable fp32 multiply-add rate of a device, the yardstick for the
// benchmarks' "achieved GFLOP/s" (issue: kernels are judged against what the device can do,
// not against a datasheet number PoCL never reaches).
#include <algorithm>
#include <chrono>
#include <vector>

#include "cl/context.h"
#include "sdmvs/cl/devices.h"
#include "sdmvs/core/error.h"

namespace sdmvs {

DevicePeak MeasurePeakGflops(const DeviceInfo& device) {
  constexpr int kChains = 8;
  // scale < 1 keeps the chains bounded (they converge to a / (1 - scale)) without denormals.
  constexpr float kScale = 0.999f;
  ocl::ClContext cl(device);
  cl::Program& program = cl.Program({"peak.cl"}, "-DPEAK_CHAINS=" + std::to_string(kChains));
  cl::Kernel kernel = cl.Kernel(program, "PeakMultiplyAdd");
  // Enough work-items to occupy every compute unit several times over.
  const size_t items = static_cast<size_t>(std::max(1, device.compute_units)) *
                       (device.type == "gpu" ? 16384 : 256);
  cl::Buffer out = cl.Allocate(items * sizeof(float), "peak-rate output");
  DevicePeak peak;
  int rounds = 64;
  try {
    kernel.setArg(0, out);
    kernel.setArg(2, kScale);
  } catch (const cl::Error& e) {
    cl.Fail(e, "peak-rate kernel arguments");
  }
  auto time_launch = [&]() {
    try {
      kernel.setArg(1, rounds);
    } catch (const cl::Error& e) {
      cl.Fail(e, "peak-rate kernel arguments");
    }
    const auto start = std::chrono::steady_clock::now();
    cl.Launch(kernel, cl::NDRange(items), cl::NullRange);
    cl.Finish("peak-rate kernel");
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  time_launch();  // PoCL compiles the work-group function at the first launch: not timed
  // Grow the work until one launch takes >= 0.2 s (timer noise < 1 %), then keep the best of
  // three launches of that size.
  for (double seconds = time_launch(); seconds < 0.2 && rounds < (1 << 26);) {
    rounds = static_cast<int>(std::min<double>(rounds * std::max(2.0, 0.25 / std::max(seconds, 1e-4)), 1 << 26));
    seconds = time_launch();
  }
  peak.seconds = time_launch();
  for (int r = 0; r < 2; ++r) peak.seconds = std::min(peak.seconds, time_launch());
  peak.flops = 2.0 * 16.0 * kChains * static_cast<double>(rounds) * static_cast<double>(items);
  peak.gflops = peak.flops / peak.seconds * 1e-9;
  std::vector<float> check(items);
  try {
    cl.queue().enqueueReadBuffer(out, CL_TRUE, 0, items * sizeof(float), check.data());
  } catch (const cl::Error& e) {
    cl.Fail(e, "peak-rate read-back");
  }
  for (float v : check) {
    if (!(v == v)) throw Error("peak-rate kernel on " + device.Id() + " returned NaN");
  }
  return peak;
}

}  // namespace sdmvs
