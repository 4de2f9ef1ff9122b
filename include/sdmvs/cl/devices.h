// OpenCL devices as the user sees them (`sdmvs devices`, `--device`). No OpenCL headers here:
// everything that touches OpenCL objects lives in src/cl and src/mvs.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace sdmvs {

struct DeviceInfo {
  int platform_index = -1;        // position in clGetPlatformIDs order
  int device_index = -1;          // position within the platform
  std::string platform;           // platform name, e.g. "Portable Computing Language"
  std::string name;               // device name
  std::string vendor;
  std::string type;               // "cpu" | "gpu" | "accelerator" | "other"
  std::string device_version;     // CL_DEVICE_VERSION
  std::string driver_version;     // CL_DRIVER_VERSION
  std::string opencl_c_version;   // CL_DEVICE_OPENCL_C_VERSION
  uint64_t global_memory = 0;     // bytes
  uint64_t max_allocation = 0;    // bytes, CL_DEVICE_MAX_MEM_ALLOC_SIZE
  uint64_t local_memory = 0;      // bytes
  int compute_units = 0;
  size_t max_work_group_size = 0;

  std::string Id() const;          // "<platform>:<device>", the --device spelling
  std::string Describe() const;    // one line: id, name, type, memory, CUs, OpenCL C
};

// Every device of every platform; empty when no OpenCL platform is installed.
std::vector<DeviceInfo> ListDevices();

// `spec` is auto | cpu | gpu | gpu:<n> | cpu:<n> | <platform>:<device>. auto prefers a GPU,
// then any device; gpu:<n> is the n-th GPU over all platforms, counting from 0.
// Throws Error("--device <spec>: ...") listing the devices present when nothing matches, and
// Error("no OpenCL platform found: install pocl-opencl-icd ...") when there is none.
DeviceInfo SelectDevice(const std::string& spec);

// All devices (for SDMVS_DEVICES=all in tests) or the auto choice otherwise.
// SDMVS_DEVICES may also hold one spec or a comma-separated list of specs ("0:0,gpu").
std::vector<DeviceInfo> DevicesFromEnvironment();

// Self-check for `sdmvs devices --check`: builds kernels/runtime_check.cl on `device`, runs
// saxpy and block_sum on a small input and compares them with the host. Returns one line
// ("saxpy and block_sum correct, program built in 0.81 s"); throws Error on any mismatch or
// OpenCL failure.
std::string CheckDevice(const DeviceInfo& device);

// Attainable fp32 rate of a device (`sdmvs devices --peak`): wide multiply-add chains
// (kernels/peak.cl), the launch grown to >= 0.2 s, best of three.
struct DevicePeak {
  double gflops = 0.0;   // 1e9 flop per second
  double flops = 0.0;    // flop in the timed launch
  double seconds = 0.0;  // wall time of the best timed launch
};
DevicePeak MeasurePeakGflops(const DeviceInfo& device);

}  // namespace sdmvs
