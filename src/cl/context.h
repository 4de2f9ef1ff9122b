// ClContext: one OpenCL context, device and in-order queue, plus the program cache. Programs
// are built from embedded kernels/*.cl files with -D defines, once per (files, defines) per
// process, and their binaries are cached on disk under $SDMVS_CACHE_DIR (default
// $XDG_CACHE_HOME/sdmvs or ~/.cache/sdmvs), keyed by device, driver, source hash and options.
// Every OpenCL failure becomes an sdmvs::Error sentence: which call, which kernel, which sizes,
// and for allocations the memory in use and the device capacity.
#pragma once
#include <CL/opencl.hpp>

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "sdmvs/cl/devices.h"

namespace sdmvs::ocl {

// Map from kernel file name ("common.cl") to its text; generated at build time.
const std::map<std::string, std::string>& EmbeddedKernelSources();

// Readable name of an OpenCL error code, e.g. "CL_OUT_OF_RESOURCES (-5)".
std::string ErrorName(cl_int code);

class ClContext {
 public:
  explicit ClContext(const DeviceInfo& device);

  const DeviceInfo& info() const { return info_; }
  cl::Context& context() { return context_; }
  cl::Device& device() { return device_; }
  cl::CommandQueue& queue() { return queue_; }

  // Program from the concatenation of `files` (in order) with `options` such as
  // "-DWINDOW_RADIUS=5 -DNUM_SOURCES=10". Built once per process; on a build failure throws
  // Error with the first lines of the build log and the options used.
  cl::Program& Program(const std::vector<std::string>& files, const std::string& options);

  // Program from literal source text (tests and self-checks); same caching and errors.
  cl::Program& ProgramFromSource(const std::string& source, const std::string& options);

  // Kernel `name` from `program`; throws Error naming the kernel if it does not exist.
  cl::Kernel Kernel(cl::Program& program, const std::string& name);

  // Device buffer of `bytes`; `what` names it in errors ("depth maps of view 3"). Tracks the
  // bytes allocated so that an allocation failure reports in-use / capacity.
  cl::Buffer Allocate(size_t bytes, const std::string& what, cl_mem_flags flags = CL_MEM_READ_WRITE);
  void Release(size_t bytes);  // bookkeeping when a buffer from Allocate is dropped
  uint64_t bytes_allocated() const { return bytes_allocated_; }
  uint64_t peak_bytes_allocated() const { return peak_bytes_allocated_; }

  // Enqueues `kernel` over `global` (rounded up to a multiple of `local` by the caller) and
  // turns a failure into Error("launch of kernel '<name>' (global AxB, local CxD) failed: ...").
  void Launch(cl::Kernel& kernel, const cl::NDRange& global, const cl::NDRange& local);

  // Wraps `e` in an Error that names `what`.
  [[noreturn]] void Fail(const cl::Error& e, const std::string& what) const;

 private:
  DeviceInfo info_;
  cl::Context context_;
  cl::Device device_;
  cl::CommandQueue queue_;
  std::mutex mutex_;
  std::map<std::string, std::unique_ptr<cl::Program>> programs_;
  uint64_t bytes_allocated_ = 0;
  uint64_t peak_bytes_allocated_ = 0;
};

}  // namespace sdmvs::ocl
