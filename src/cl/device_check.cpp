// CheckDevice: the smallest end-to-end proof that a device is usable by sdmvs (build with -D
// defines, buffers, a launch with work-group barriers, read-back).
#include <chrono>
#include <cstdio>
#include <vector>

#include "cl/context.h"
#include "sdmvs/cl/devices.h"
#include "sdmvs/core/error.h"

namespace sdmvs {

std::string CheckDevice(const DeviceInfo& device) {
  // Integer-valued inputs and a = 2.5 keep every product and sum exact in float, so the
  // comparison can be exact whether or not the compiler contracts a * x + y into an fma.
  constexpr cl_uint kCount = 1000;  // not a multiple of the block: exercises the tail
  constexpr size_t kBlock = 64;
  const float a = 2.5f;
  std::vector<float> x(kCount), y(kCount);
  for (cl_uint i = 0; i < kCount; ++i) {
    x[i] = static_cast<float>(static_cast<int>(i % 97) - 48);
    y[i] = static_cast<float>(i % 13);
  }
  const size_t global = (kCount + kBlock - 1) / kBlock * kBlock;
  const size_t blocks = global / kBlock;

  ocl::ClContext cl(device);
  const auto start = std::chrono::steady_clock::now();
  cl::Program& program = cl.Program({"runtime_check.cl"}, "-DSAXPY_A=2.5f -DBLOCK_SIZE=" + std::to_string(kBlock));
  const double build_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  cl::Kernel saxpy = cl.Kernel(program, "saxpy");
  cl::Kernel block_sum = cl.Kernel(program, "block_sum");
  cl::Buffer x_buffer = cl.Allocate(kCount * sizeof(float), "self-check input");
  cl::Buffer y_buffer = cl.Allocate(kCount * sizeof(float), "self-check output");
  cl::Buffer sums_buffer = cl.Allocate(blocks * sizeof(float), "self-check block sums");
  std::vector<float> y_device(kCount), sums_device(blocks);
  try {
    cl.queue().enqueueWriteBuffer(x_buffer, CL_FALSE, 0, kCount * sizeof(float), x.data());
    cl.queue().enqueueWriteBuffer(y_buffer, CL_FALSE, 0, kCount * sizeof(float), y.data());
    saxpy.setArg(0, x_buffer);
    saxpy.setArg(1, y_buffer);
    saxpy.setArg(2, kCount);
    block_sum.setArg(0, x_buffer);
    block_sum.setArg(1, sums_buffer);
    block_sum.setArg(2, kCount);
  } catch (const cl::Error& e) {
    cl.Fail(e, "self-check setup");
  }
  cl.Launch(saxpy, cl::NDRange(global), cl::NDRange(kBlock));
  cl.Launch(block_sum, cl::NDRange(global), cl::NDRange(kBlock));
  try {
    cl.queue().enqueueReadBuffer(y_buffer, CL_TRUE, 0, kCount * sizeof(float), y_device.data());
    cl.queue().enqueueReadBuffer(sums_buffer, CL_TRUE, 0, blocks * sizeof(float), sums_device.data());
  } catch (const cl::Error& e) {
    cl.Fail(e, "self-check read-back");
  }
  cl.Finish("self-check");

  for (cl_uint i = 0; i < kCount; ++i) {
    const float expected = a * x[i] + y[i];
    if (y_device[i] != expected) {
      throw Error("device " + device.Id() + " self-check: saxpy[" + std::to_string(i) + "] = " +
                  std::to_string(y_device[i]) + ", expected " + std::to_string(expected));
    }
  }
  for (size_t b = 0; b < blocks; ++b) {
    float expected = 0.0f;
    for (size_t i = b * kBlock; i < std::min<size_t>((b + 1) * kBlock, kCount); ++i) expected += x[i];
    if (sums_device[b] != expected) {
      throw Error("device " + device.Id() + " self-check: block_sum[" + std::to_string(b) +
                  "] = " + std::to_string(sums_device[b]) + ", expected " + std::to_string(expected));
    }
  }
  char text[160];
  std::snprintf(text, sizeof(text), "saxpy and block_sum correct, program %s in %.2f s",
                cl.last_program_from_cache() ? "loaded from the disk cache" : "built", build_seconds);
  return text;
}

}  // namespace sdmvs
