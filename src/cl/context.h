// ClContext: one OpenCL context, device and in-order queue, plus the program cache. Programs
// are built from embedded kernels/*.cl files with -D defines, once per (files, defines) per
// process, and their binaries are cached on disk under DefaultKernelCacheDir() ($SDMVS_CACHE_DIR,
// else $XDG_CACHE_HOME/sdmvs/kernels, else ~/.cache/sdmvs/kernels), keyed by platform, device,
// driver, source hash and options.
// Every OpenCL failure becomes an sdmvs::Error sentence: which call, which kernel, which sizes,
// and for allocations the memory in use and the device capacity.
//
// Test / debug knobs, read from the environment when a ClContext is made (never needed in
// normal use; docs/errors.md shows them in use):
//   SDMVS_EXTRA_CL_OPTIONS     appended to the build options of every program (and its cache
//                              key), e.g. "-DWINDOW_RADIUS=oops" to provoke a build failure.
//   SDMVS_DEBUG_DEVICE_MEMORY  a byte count ("2M"): Allocate fails once the bytes in use would
//                              exceed it, as a device that reports more memory than it can give.
#pragma once
#include <CL/opencl.hpp>

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "sdmvs/cl/devices.h"
#include "sdmvs/util/digest.h"

namespace sdmvs::ocl {

// Kernel file name ("common.cl") -> its text.
using KernelSources = std::map<std::string, std::string>;

// The library's kernels/*.cl, generated at build time (cmake/EmbedKernels.cmake).
const KernelSources& EmbeddedKernelSources();

// Readable name of an OpenCL error code, e.g. "CL_OUT_OF_RESOURCES (-5)".
std::string ErrorName(cl_int code);

// The OpenCL device that `info` (from ListDevices) names, and its platform; throws Error when
// the indices no longer name a device of that name.
cl::Device FindClDevice(const DeviceInfo& info, cl::Platform* platform = nullptr);

// Folder for cached program binaries, read from the environment at each call; "" when neither
// $SDMVS_CACHE_DIR, $XDG_CACHE_HOME nor $HOME is set (the disk cache is then off).
std::string DefaultKernelCacheDir();

// The cache keys and checksums use the project's FNV-1a (sdmvs/util/digest.h).
using ::sdmvs::Fnv1a64;

class ClContext {
 public:
  // The disk cache folder is DefaultKernelCacheDir() at construction time.
  explicit ClContext(const DeviceInfo& device);

  const DeviceInfo& info() const { return info_; }
  cl::Context& context() { return context_; }
  cl::Device& device() { return device_; }
  cl::CommandQueue& queue() { return queue_; }

  // Program from the concatenation of `files` (in order) with `options` such as
  // "-DWINDOW_RADIUS=5 -DNUM_SOURCES=10". Built once per process; on a build failure throws
  // a one-line Error with the options used, the log's first error line and the path of a file
  // holding the whole build log. Each file is preceded
  // by `#line 1 "<file>"`, so build logs name the file and line.
  cl::Program& Program(const std::vector<std::string>& files, const std::string& options);
  // The same with kernel files of a benchmark or a test beside the library's: a name is
  // looked up in `more` first, then among the embedded kernels.
  cl::Program& Program(const std::vector<std::string>& files, const std::string& options,
                       const KernelSources& more);

  // Program from literal source text (tests and self-checks); same caching and errors.
  cl::Program& ProgramFromSource(const std::string& source, const std::string& options);

  // Kernel `name` from `program`; throws Error naming the kernel if it does not exist.
  cl::Kernel Kernel(cl::Program& program, const std::string& name);

  // Device buffer of `bytes`; `what` names it in errors ("depth maps of view 3"). Tracks the
  // bytes allocated so that an allocation failure reports in-use / capacity (and so that tests
  // can compare PatchMatch's memory estimate with what was really asked for). Drivers may
  // defer the real allocation to the first use, so a later Launch/Finish can still run out.
  cl::Buffer Allocate(size_t bytes, const std::string& what, cl_mem_flags flags = CL_MEM_READ_WRITE);
  void Release(size_t bytes);  // bookkeeping when a buffer from Allocate is dropped
  uint64_t bytes_allocated() const { return bytes_allocated_; }
  uint64_t peak_bytes_allocated() const { return peak_bytes_allocated_; }
  uint64_t allocations() const { return allocations_; }  // successful Allocate calls so far

  // Enqueues `kernel` over `global` (rounded up to a multiple of `local` by the caller) and
  // turns a failure into Error("launch of kernel '<name>' (global AxB, local CxD) failed: ...").
  // cl::NullRange as `local` lets the driver choose.
  void Launch(cl::Kernel& kernel, const cl::NDRange& global, const cl::NDRange& local);

  // queue().finish(); errors of earlier launches surface here and name `what`.
  void Finish(const std::string& what);
  // Device time per kernel (OpenCL profiling events of every Launch), summed since the last
  // call; launches still in the queue are waited for.
  struct KernelTime {
    int64_t launches = 0;
    double seconds = 0.0;  // CL_PROFILING_COMMAND_END - START, summed
  };
  std::map<std::string, KernelTime> TakeKernelTimes();

  // Wraps `e` in an Error that names `what`.
  [[noreturn]] void Fail(const cl::Error& e, const std::string& what) const;

  // Disk cache introspection (tests, `sdmvs devices --check`).
  const std::string& cache_dir() const { return cache_dir_; }
  // Whether the program most recently returned by Program/ProgramFromSource came from a
  // cached binary on disk (false when built from source or found in the in-process map).
  bool last_program_from_cache() const { return last_program_from_cache_; }
  // Cache file of that program ("" when the disk cache is off).
  const std::string& last_program_cache_file() const { return last_program_cache_file_; }
  int programs_built_from_source() const { return programs_built_from_source_; }
  int programs_loaded_from_cache() const { return programs_loaded_from_cache_; }

 private:
  // Returns the program for `source` + `options`, from the in-process map, the disk cache or a
  // source build, in that order. `label` names the source in errors ("kernels a.cl, b.cl").
  cl::Program& GetProgram(const std::string& map_key, const std::string& label,
                          const std::string& source, const std::string& options);
  std::unique_ptr<cl::Program> LoadCachedBinary(const std::string& path, const std::string& key,
                                                const std::string& options);
  void StoreCachedBinary(const std::string& path, const std::string& key, const cl::Program& program);
  std::string DeviceLabel() const;  // "<name> (<id>)"
  std::string MemoryText() const;   // "<used> MiB in use of <global> MiB (max single ...)"
  // Writes a failed build's full log next to the kernel cache (or in the temp folder); returns
  // its path, "" when it could not be written.
  std::string SaveBuildLog(const std::string& key, const std::string& log) const;

  DeviceInfo info_;
  cl::Platform platform_;
  cl::Context context_;
  cl::Device device_;
  cl::CommandQueue queue_;
  std::string cache_dir_;
  std::mutex mutex_;
  std::map<std::string, std::unique_ptr<cl::Program>> programs_;
  std::map<cl_program, std::string> program_labels_;    // for Kernel() errors
  std::map<std::string, std::string> cache_files_;      // map key -> cache file
  bool last_program_from_cache_ = false;
  std::string last_program_cache_file_;
  int programs_built_from_source_ = 0;
  int programs_loaded_from_cache_ = 0;
  uint64_t bytes_allocated_ = 0;
  uint64_t peak_bytes_allocated_ = 0;
  // Launch events not read yet, and the per-kernel sums they were read into.
  void CollectKernelTimes();
  std::vector<std::pair<std::string, cl::Event>> pending_launches_;
  std::map<std::string, KernelTime> kernel_times_;
  uint64_t allocations_ = 0;
  std::string extra_options_;          // $SDMVS_EXTRA_CL_OPTIONS
  std::string debug_memory_text_;      // $SDMVS_DEBUG_DEVICE_MEMORY as given
  uint64_t debug_memory_limit_ = 0;    // its value in bytes; 0 = off
};

}  // namespace sdmvs::ocl
