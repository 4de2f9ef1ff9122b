// OpenCL context, program build with an on-disk binary cache, and readable errors.
//
// Cache file layout (all integers little-endian uint64):
//   "SDMVS-CLBIN 1\n" | key length | key text | binary length | FNV-1a of binary | binary
// The key text (platform, device, driver, options, source length and hash) is stored in full
// and compared on load, and the payload checksum is verified before the binary reaches the
// driver: a truncated, corrupted or stale file is thus never handed to OpenCL, and a binary
// the driver still rejects makes us rebuild from source silently.
#include "cl/context.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/util/atomic_file.h"
#include "sdmvs/util/byte_size.h"

namespace fs = std::filesystem;

namespace sdmvs::ocl {
namespace {

constexpr char kCacheMagic[] = "SDMVS-CLBIN 1\n";
constexpr size_t kBuildLogLineChars = 300;  // a longer log line is cut in an Error
constexpr uint64_t kMaxCachedBytes = 1ull << 30;  // a larger size field means a corrupt file

std::string MiB(uint64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", static_cast<double>(bytes) / (1024.0 * 1024.0));
  return text;
}

std::string RangeText(const cl::NDRange& range) {
  if (range.dimensions() == 0) return "auto";
  std::string text;
  const size_t* sizes = range;
  for (size_t i = 0; i < range.dimensions(); ++i) {
    if (i > 0) text += "x";
    text += std::to_string(sizes[i]);
  }
  return text;
}

// The line of a build log that says what went wrong first: the first "error" line, else the
// first non-blank one.
std::string FirstErrorLine(const std::string& log) {
  std::istringstream in(log);
  std::string line, first;
  while (std::getline(in, line)) {
    const size_t begin = line.find_first_not_of(" \t\r");
    if (begin == std::string::npos) continue;
    line = line.substr(begin);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.size() > kBuildLogLineChars) line = line.substr(0, kBuildLogLineChars) + " ...";
    if (first.empty()) first = line;
    if (line.find("error") != std::string::npos) return line;
  }
  return first;
}

// Some OpenCL compilers (PoCL's clang) print "2 warnings and 13 errors generated." straight to
// the process's stderr while clBuildProgram runs, besides the build log. sdmvs promises one
// error line on stderr, so stderr points at a temporary file while a program builds from source
// (anything another thread prints meanwhile lands there too); the text joins the saved log.
class StderrCapture {
 public:
  StderrCapture() {
    std::fflush(stderr);
    file_ = std::tmpfile();
    if (file_ == nullptr) return;
    saved_ = ::dup(2);
    if (saved_ < 0 || ::dup2(::fileno(file_), 2) < 0) Restore();
  }
  ~StderrCapture() { Finish(); }
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;

  // Restores stderr and returns what was printed meanwhile.
  std::string Finish() {
    if (file_ == nullptr) return text_;
    std::fflush(stderr);
    Restore();
    std::rewind(file_);
    char buffer[4096];
    size_t n;
    while ((n = std::fread(buffer, 1, sizeof(buffer), file_)) > 0) text_.append(buffer, n);
    std::fclose(file_);
    file_ = nullptr;
    return text_;
  }

 private:
  void Restore() {
    if (saved_ >= 0) {
      ::dup2(saved_, 2);
      ::close(saved_);
      saved_ = -1;
    }
  }
  std::FILE* file_ = nullptr;
  int saved_ = -1;
  std::string text_;
};

void PutU64(std::ostream& out, uint64_t value) {
  unsigned char bytes[8];
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<unsigned char>(value >> (8 * i));
  out.write(reinterpret_cast<const char*>(bytes), 8);
}

bool GetU64(std::istream& in, uint64_t* value) {
  unsigned char bytes[8];
  if (!in.read(reinterpret_cast<char*>(bytes), 8)) return false;
  *value = 0;
  for (int i = 0; i < 8; ++i) *value |= static_cast<uint64_t>(bytes[i]) << (8 * i);
  return true;
}

bool IsAllocationFailure(cl_int code) {
  return code == CL_MEM_OBJECT_ALLOCATION_FAILURE || code == CL_OUT_OF_RESOURCES ||
         code == CL_INVALID_BUFFER_SIZE || code == CL_OUT_OF_HOST_MEMORY;
}

}  // namespace

std::string ErrorName(cl_int code) {
  // Literal numbers: with CL_TARGET_OPENCL_VERSION 120 the headers omit the 2.x/3.x codes.
  static const std::map<cl_int, const char*> names = {
      {0, "CL_SUCCESS"},
      {-1, "CL_DEVICE_NOT_FOUND"},
      {-2, "CL_DEVICE_NOT_AVAILABLE"},
      {-3, "CL_COMPILER_NOT_AVAILABLE"},
      {-4, "CL_MEM_OBJECT_ALLOCATION_FAILURE"},
      {-5, "CL_OUT_OF_RESOURCES"},
      {-6, "CL_OUT_OF_HOST_MEMORY"},
      {-7, "CL_PROFILING_INFO_NOT_AVAILABLE"},
      {-8, "CL_MEM_COPY_OVERLAP"},
      {-9, "CL_IMAGE_FORMAT_MISMATCH"},
      {-10, "CL_IMAGE_FORMAT_NOT_SUPPORTED"},
      {-11, "CL_BUILD_PROGRAM_FAILURE"},
      {-12, "CL_MAP_FAILURE"},
      {-13, "CL_MISALIGNED_SUB_BUFFER_OFFSET"},
      {-14, "CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST"},
      {-15, "CL_COMPILE_PROGRAM_FAILURE"},
      {-16, "CL_LINKER_NOT_AVAILABLE"},
      {-17, "CL_LINK_PROGRAM_FAILURE"},
      {-18, "CL_DEVICE_PARTITION_FAILED"},
      {-19, "CL_KERNEL_ARG_INFO_NOT_AVAILABLE"},
      {-30, "CL_INVALID_VALUE"},
      {-31, "CL_INVALID_DEVICE_TYPE"},
      {-32, "CL_INVALID_PLATFORM"},
      {-33, "CL_INVALID_DEVICE"},
      {-34, "CL_INVALID_CONTEXT"},
      {-35, "CL_INVALID_QUEUE_PROPERTIES"},
      {-36, "CL_INVALID_COMMAND_QUEUE"},
      {-37, "CL_INVALID_HOST_PTR"},
      {-38, "CL_INVALID_MEM_OBJECT"},
      {-39, "CL_INVALID_IMAGE_FORMAT_DESCRIPTOR"},
      {-40, "CL_INVALID_IMAGE_SIZE"},
      {-41, "CL_INVALID_SAMPLER"},
      {-42, "CL_INVALID_BINARY"},
      {-43, "CL_INVALID_BUILD_OPTIONS"},
      {-44, "CL_INVALID_PROGRAM"},
      {-45, "CL_INVALID_PROGRAM_EXECUTABLE"},
      {-46, "CL_INVALID_KERNEL_NAME"},
      {-47, "CL_INVALID_KERNEL_DEFINITION"},
      {-48, "CL_INVALID_KERNEL"},
      {-49, "CL_INVALID_ARG_INDEX"},
      {-50, "CL_INVALID_ARG_VALUE"},
      {-51, "CL_INVALID_ARG_SIZE"},
      {-52, "CL_INVALID_KERNEL_ARGS"},
      {-53, "CL_INVALID_WORK_DIMENSION"},
      {-54, "CL_INVALID_WORK_GROUP_SIZE"},
      {-55, "CL_INVALID_WORK_ITEM_SIZE"},
      {-56, "CL_INVALID_GLOBAL_OFFSET"},
      {-57, "CL_INVALID_EVENT_WAIT_LIST"},
      {-58, "CL_INVALID_EVENT"},
      {-59, "CL_INVALID_OPERATION"},
      {-60, "CL_INVALID_GL_OBJECT"},
      {-61, "CL_INVALID_BUFFER_SIZE"},
      {-62, "CL_INVALID_MIP_LEVEL"},
      {-63, "CL_INVALID_GLOBAL_WORK_SIZE"},
      {-64, "CL_INVALID_PROPERTY"},
      {-65, "CL_INVALID_IMAGE_DESCRIPTOR"},
      {-66, "CL_INVALID_COMPILER_OPTIONS"},
      {-67, "CL_INVALID_LINKER_OPTIONS"},
      {-68, "CL_INVALID_DEVICE_PARTITION_COUNT"},
      {-69, "CL_INVALID_PIPE_SIZE"},
      {-70, "CL_INVALID_DEVICE_QUEUE"},
      {-71, "CL_INVALID_SPEC_ID"},
      {-72, "CL_MAX_SIZE_RESTRICTION_EXCEEDED"},
      {-1000, "CL_INVALID_GL_SHAREGROUP_REFERENCE_KHR"},
      {-1001, "CL_PLATFORM_NOT_FOUND_KHR"},
  };
  const auto it = names.find(code);
  const std::string name = it != names.end() ? it->second : "unknown OpenCL error";
  return name + " (" + std::to_string(code) + ")";
}

std::string DefaultKernelCacheDir() {
  const auto env = [](const char* name) -> std::string {
    const char* value = std::getenv(name);
    return value ? value : "";
  };
  if (!env("SDMVS_CACHE_DIR").empty()) return env("SDMVS_CACHE_DIR");
  if (!env("XDG_CACHE_HOME").empty()) return (fs::path(env("XDG_CACHE_HOME")) / "sdmvs" / "kernels").string();
  if (!env("HOME").empty()) return (fs::path(env("HOME")) / ".cache" / "sdmvs" / "kernels").string();
  return "";
}

ClContext::ClContext(const DeviceInfo& device) : info_(device), cache_dir_(DefaultKernelCacheDir()) {
  if (const char* extra = std::getenv("SDMVS_EXTRA_CL_OPTIONS")) extra_options_ = extra;
  if (const char* limit = std::getenv("SDMVS_DEBUG_DEVICE_MEMORY")) {
    if (*limit != '\0') {
      debug_memory_text_ = limit;
      debug_memory_limit_ = ParseByteSize(limit, "SDMVS_DEBUG_DEVICE_MEMORY");
    }
  }
  device_ = FindClDevice(info_, &platform_);
  try {
    context_ = cl::Context(device_);
    queue_ = cl::CommandQueue(context_, device_, CL_QUEUE_PROFILING_ENABLE);
  } catch (const cl::Error& e) {
    Fail(e, "creating an OpenCL context and queue");
  }
}

std::string ClContext::DeviceLabel() const { return info_.name + " (" + info_.Id() + ")"; }

std::string ClContext::MemoryText() const {
  if (debug_memory_limit_ > 0) {
    return MiB(bytes_allocated_) + " MiB in use of " + MiB(debug_memory_limit_) +
           " MiB (SDMVS_DEBUG_DEVICE_MEMORY=" + debug_memory_text_ + " simulates a device of " +
           "that size; the device reports " + MiB(info_.global_memory) + " MiB)";
  }
  return MiB(bytes_allocated_) + " MiB in use of " + MiB(info_.global_memory) +
         " MiB (max single allocation " + MiB(info_.max_allocation) + " MiB)";
}

std::string ClContext::SaveBuildLog(const std::string& key, const std::string& log) const {
  std::error_code ec;
  const fs::path folder = !cache_dir_.empty() ? fs::path(cache_dir_) / "build-logs"
                                              : fs::temp_directory_path(ec) / "sdmvs-build-logs";
  if (ec) return "";
  const std::string path = (folder / (Hex64(Fnv1a64(key)) + ".log")).string();
  try {
    WriteFileAtomically(path, [&](std::ostream& out) { out << key << "\nbuild log:\n" << log << "\n"; });
  } catch (const Error&) {
    return "";
  }
  return path;
}

void ClContext::Fail(const cl::Error& e, const std::string& what) const {
  throw Error(what + " failed on " + DeviceLabel() + ": " + e.what() + " returned " +
              ErrorName(e.err()));
}

cl::Program& ClContext::Program(const std::vector<std::string>& files, const std::string& options) {
  return Program(files, options, KernelSources());
}

cl::Program& ClContext::Program(const std::vector<std::string>& files, const std::string& options,
                                const KernelSources& more) {
  Require(!files.empty(), "building kernels: no kernel file given");
  const KernelSources& sources = EmbeddedKernelSources();
  std::string source, names, map_key = "files:";
  for (const std::string& file : files) {
    const auto in_more = more.find(file);
    const auto in_library = sources.find(file);
    const std::string* text = in_more != more.end() ? &in_more->second
                              : in_library != sources.end() ? &in_library->second
                                                            : nullptr;
    if (text == nullptr) {
      std::string known;
      for (const auto& entry : sources) known += (known.empty() ? "" : ", ") + entry.first;
      for (const auto& entry : more) known += ", " + entry.first;
      throw Error("kernel file '" + file + "' is not embedded in this build (known: " + known + ")");
    }
    source += "#line 1 \"" + file + "\"\n" + *text;
    if (source.back() != '\n') source += '\n';
    names += (names.empty() ? "" : ", ") + file;
    map_key += file + "\n";
  }
  return GetProgram(map_key + "\x1f" + options, "kernels " + names, source, options);
}

cl::Program& ClContext::ProgramFromSource(const std::string& source, const std::string& options) {
  // The #line gives build logs a stable file name instead of the driver's temporary file.
  return GetProgram("source:" + source + "\x1f" + options, "kernels from inline source",
                    "#line 1 \"inline_source.cl\"\n" + source, options);
}

cl::Program& ClContext::GetProgram(const std::string& map_key_in, const std::string& label,
                                   const std::string& source, const std::string& options_in) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string options =
      extra_options_.empty() ? options_in : options_in + " " + extra_options_;
  const std::string map_key = map_key_in + "\x1f" + extra_options_;
  last_program_from_cache_ = false;
  const auto known = programs_.find(map_key);
  if (known != programs_.end()) {
    last_program_cache_file_ = cache_files_[map_key];
    return *known->second;
  }

  std::string key;
  try {
    key = "platform: " + info_.platform + "\nplatform version: " +
          platform_.getInfo<CL_PLATFORM_VERSION>() + "\ndevice: " + info_.name +
          "\ndevice version: " + info_.device_version + "\ndriver: " + info_.driver_version +
          "\noptions: " + options + "\nsource bytes: " + std::to_string(source.size()) +
          "\nsource fnv1a64: " + Hex64(Fnv1a64(source)) + "\n";
  } catch (const cl::Error& e) {
    Fail(e, "querying the platform version");
  }
  last_program_cache_file_ =
      cache_dir_.empty() ? "" : (fs::path(cache_dir_) / (Hex64(Fnv1a64(key)) + ".clbin")).string();

  std::unique_ptr<cl::Program> program;
  if (!last_program_cache_file_.empty()) {
    program = LoadCachedBinary(last_program_cache_file_, key, options);
  }
  if (program) {
    last_program_from_cache_ = true;
    ++programs_loaded_from_cache_;
  } else {
    const std::string failed = "building " + label + " with options '" + options + "' failed on " +
                               DeviceLabel();
    StderrCapture compiler_chatter;
    try {
      program = std::make_unique<cl::Program>(context_, source);
      program->build(std::vector<cl::Device>{device_}, options.c_str());
      compiler_chatter.Finish();
    } catch (const cl::Error& e) {
      const std::string chatter = compiler_chatter.Finish();
      std::string log;
      try {
        if (program) log = program->getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_);
      } catch (const cl::Error&) {
        log.clear();
      }
      // One line: the first error of the log; the whole log goes to a file for the curious.
      const std::string saved =
          SaveBuildLog(key, log + (chatter.empty() ? "" : "\ncompiler output on stderr:\n" + chatter));
      throw Error(failed + ": " + ErrorName(e.err()) + ": " +
                  (log.empty() ? std::string("the driver gave no build log") : FirstErrorLine(log)) +
                  (saved.empty() ? std::string() : " (full build log: " + saved + ")"));
    }
    ++programs_built_from_source_;
    if (!last_program_cache_file_.empty()) StoreCachedBinary(last_program_cache_file_, key, *program);
  }
  program_labels_[(*program)()] = label;
  cache_files_[map_key] = last_program_cache_file_;
  return *(programs_[map_key] = std::move(program));
}

std::unique_ptr<cl::Program> ClContext::LoadCachedBinary(const std::string& path,
                                                         const std::string& key,
                                                         const std::string& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return nullptr;
  std::string magic(sizeof(kCacheMagic) - 1, '\0');
  uint64_t key_size = 0, binary_size = 0, checksum = 0;
  if (!in.read(&magic[0], magic.size()) || magic != kCacheMagic) return nullptr;
  if (!GetU64(in, &key_size) || key_size != key.size()) return nullptr;
  std::string stored_key(key_size, '\0');
  if (!in.read(&stored_key[0], key_size) || stored_key != key) return nullptr;
  if (!GetU64(in, &binary_size) || !GetU64(in, &checksum)) return nullptr;
  if (binary_size == 0 || binary_size > kMaxCachedBytes) return nullptr;
  std::string binary(binary_size, '\0');
  if (!in.read(&binary[0], binary_size) || in.peek() != std::char_traits<char>::eof()) return nullptr;
  if (Fnv1a64(binary) != checksum) return nullptr;
  try {
    cl::Program::Binaries binaries{std::vector<unsigned char>(binary.begin(), binary.end())};
    auto program = std::make_unique<cl::Program>(context_, std::vector<cl::Device>{device_}, binaries);
    program->build(std::vector<cl::Device>{device_}, options.c_str());
    return program;
  } catch (const cl::Error&) {
    return nullptr;  // e.g. a driver that changed without changing its version string
  }
}

void ClContext::StoreCachedBinary(const std::string& path, const std::string& key,
                                  const cl::Program& program) {
  // The cache only saves time: an unreadable binary or an unwritable folder is not an error.
  std::string binary;
  try {
    const cl::Program::Binaries binaries = program.getInfo<CL_PROGRAM_BINARIES>();
    if (binaries.size() != 1 || binaries[0].empty()) return;
    binary.assign(binaries[0].begin(), binaries[0].end());
  } catch (const cl::Error&) {
    return;
  }
  try {
    WriteFileAtomically(path, [&](std::ostream& out) {
      out.write(kCacheMagic, sizeof(kCacheMagic) - 1);
      PutU64(out, key.size());
      out.write(key.data(), key.size());
      PutU64(out, binary.size());
      PutU64(out, Fnv1a64(binary));
      out.write(binary.data(), binary.size());
    });
  } catch (const Error&) {
  }
}

cl::Kernel ClContext::Kernel(cl::Program& program, const std::string& name) {
  std::string label, available;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = program_labels_.find(program());
    label = it != program_labels_.end() ? it->second : "a program";
  }
  try {
    return cl::Kernel(program, name.c_str());
  } catch (const cl::Error& e) {
    try {
      available = program.getInfo<CL_PROGRAM_KERNEL_NAMES>();
      while (!available.empty() && available.back() == '\0') available.pop_back();
      for (size_t at = available.find(';'); at != std::string::npos; at = available.find(';', at)) {
        available.replace(at, 1, ", ");
      }
    } catch (const cl::Error&) {
      available = "?";
    }
    throw Error("kernel '" + name + "' not found in " + label + " on " + DeviceLabel() + " (" +
                ErrorName(e.err()) + "; kernels present: " + available + ")");
  }
}

cl::Buffer ClContext::Allocate(size_t bytes, const std::string& what, cl_mem_flags flags) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string failed = "cannot allocate " + MiB(bytes) + " MiB for " + what + " on " +
                             DeviceLabel() + ": " + MemoryText();
  const std::string advice = "; reduce --max_image_size or --max_src_images";
  if (bytes > info_.max_allocation) throw Error(failed + advice);
  if (debug_memory_limit_ > 0 && bytes_allocated_ + bytes > debug_memory_limit_) {
    throw Error(failed + advice);
  }
  cl::Buffer buffer;
  try {
    // OpenCL rejects empty buffers; an empty array still gets a valid (1-byte) object.
    buffer = cl::Buffer(context_, flags, bytes > 0 ? bytes : 1);
  } catch (const cl::Error& e) {
    if (IsAllocationFailure(e.err())) {
      throw Error(failed + ", " + e.what() + " returned " + ErrorName(e.err()) + advice);
    }
    Fail(e, "creating a buffer of " + MiB(bytes) + " MiB for " + what);
  }
  bytes_allocated_ += bytes;
  peak_bytes_allocated_ = std::max(peak_bytes_allocated_, bytes_allocated_);
  ++allocations_;
  return buffer;
}

void ClContext::Release(size_t bytes) {
  std::lock_guard<std::mutex> lock(mutex_);
  bytes_allocated_ -= std::min<uint64_t>(bytes, bytes_allocated_);
}

void ClContext::Launch(cl::Kernel& kernel, const cl::NDRange& global, const cl::NDRange& local) {
  std::string name = "?";
  try {
    name = kernel.getInfo<CL_KERNEL_FUNCTION_NAME>();
    while (!name.empty() && name.back() == '\0') name.pop_back();
  } catch (const cl::Error&) {
  }
  const std::string failed = "launch of kernel '" + name + "' (global " + RangeText(global) +
                             ", local " + RangeText(local) + ") on " + DeviceLabel() + " failed: ";
  if (global.dimensions() == 0) throw Error(failed + "empty global size");
  if (local.dimensions() != 0) {
    if (local.dimensions() != global.dimensions()) {
      throw Error(failed + "global and local sizes have different dimensions");
    }
    const size_t* g = global;
    const size_t* l = local;
    for (size_t i = 0; i < global.dimensions(); ++i) {
      if (l[i] == 0 || g[i] % l[i] != 0) {
        throw Error(failed + "the global size must be a multiple of the local size "
                             "(OpenCL 1.2 has no non-uniform work-groups)");
      }
    }
  }
  try {
    // Bounded bookkeeping: a long run reads its finished events every few thousand launches.
    if (pending_launches_.size() >= 4096) CollectKernelTimes();
    cl::Event event;
    queue_.enqueueNDRangeKernel(kernel, cl::NullRange, global, local, nullptr, &event);
    pending_launches_.emplace_back(name, event);
  } catch (const cl::Error& e) {
    std::string detail = ErrorName(e.err());
    if (e.err() == CL_INVALID_WORK_GROUP_SIZE || e.err() == CL_INVALID_WORK_ITEM_SIZE) {
      try {
        const auto required = kernel.getWorkGroupInfo<CL_KERNEL_COMPILE_WORK_GROUP_SIZE>(device_);
        if (required[0] != 0) {
          detail += "; this kernel was compiled for local size " + std::to_string(required[0]) +
                    "x" + std::to_string(required[1]) + "x" + std::to_string(required[2]);
        }
        detail += "; this kernel allows at most " +
                  std::to_string(kernel.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(device_)) +
                  " work-items per group, the device " + std::to_string(info_.max_work_group_size);
      } catch (const cl::Error&) {
      }
    } else if (IsAllocationFailure(e.err())) {
      detail += "; " + MemoryText() + "; reduce --max_image_size or --max_src_images";
    } else if (e.err() == CL_INVALID_KERNEL_ARGS) {
      detail += "; an argument was not set";
    }
    throw Error(failed + detail);
  }
}

void ClContext::CollectKernelTimes() {
  for (auto& [name, event] : pending_launches_) {
    KernelTime& t = kernel_times_[name];
    ++t.launches;
    try {
      event.wait();
      const cl_ulong start = event.getProfilingInfo<CL_PROFILING_COMMAND_START>();
      const cl_ulong end = event.getProfilingInfo<CL_PROFILING_COMMAND_END>();
      if (end > start) t.seconds += static_cast<double>(end - start) * 1e-9;
    } catch (const cl::Error&) {
      // A failed launch reports itself through Finish; profiling is best effort.
    }
  }
  pending_launches_.clear();
}

std::map<std::string, ClContext::KernelTime> ClContext::TakeKernelTimes() {
  CollectKernelTimes();
  std::map<std::string, KernelTime> times;
  times.swap(kernel_times_);
  return times;
}

void ClContext::Finish(const std::string& what) {
  try {
    queue_.finish();
  } catch (const cl::Error& e) {
    std::string detail = ErrorName(e.err());
    if (IsAllocationFailure(e.err())) {
      detail += "; " + MemoryText() + "; reduce --max_image_size or --max_src_images";
    }
    throw Error(what + " failed on " + DeviceLabel() + " while waiting for the queue: " + detail);
  }
}

}  // namespace sdmvs::ocl
