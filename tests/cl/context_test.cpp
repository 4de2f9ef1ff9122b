// OpenCL runtime: device listing and --device spellings, -D specialised builds checked against
// the host, the on-disk binary cache (hit, key separation, corruption), and the error texts.
#include "cl/context.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "sdmvs/core/error.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

using ocl::ClContext;

using test::ErrorOf;

// Points SDMVS_CACHE_DIR at `dir` for the lifetime of the object.
class ScopedCacheDir {
 public:
  explicit ScopedCacheDir(const std::string& dir) {
    if (const char* old = std::getenv("SDMVS_CACHE_DIR")) old_ = old, had_old_ = true;
    setenv("SDMVS_CACHE_DIR", dir.c_str(), 1);
  }
  ~ScopedCacheDir() {
    if (had_old_) {
      setenv("SDMVS_CACHE_DIR", old_.c_str(), 1);
    } else {
      unsetenv("SDMVS_CACHE_DIR");
    }
  }

 private:
  std::string old_;
  bool had_old_ = false;
};

std::string Options(float a, int block) {
  return "-DSAXPY_A=" + std::to_string(a) + "f -DBLOCK_SIZE=" + std::to_string(block);
}

// Runs saxpy and block_sum from `program` and compares with the host. Inputs are integer
// valued and a has few mantissa bits, so every result is exact in float (fma or not).
void ExpectRuntimeCheckCorrect(ClContext& cl, cl::Program& program, float a, size_t block) {
  const cl_uint n = 1000;  // not a multiple of any block size used: exercises the tail
  std::vector<float> x(n), y(n);
  for (cl_uint i = 0; i < n; ++i) {
    x[i] = static_cast<float>(static_cast<int>((i * 7919u) % 201u) - 100);
    y[i] = static_cast<float>(i % 17);
  }
  const size_t global = (n + block - 1) / block * block;
  cl::Buffer xb = cl.Allocate(n * sizeof(float), "x");
  cl::Buffer yb = cl.Allocate(n * sizeof(float), "y");
  cl::Buffer sb = cl.Allocate(global / block * sizeof(float), "sums");
  cl.queue().enqueueWriteBuffer(xb, CL_TRUE, 0, n * sizeof(float), x.data());
  cl.queue().enqueueWriteBuffer(yb, CL_TRUE, 0, n * sizeof(float), y.data());
  cl::Kernel saxpy = cl.Kernel(program, "saxpy");
  saxpy.setArg(0, xb);
  saxpy.setArg(1, yb);
  saxpy.setArg(2, n);
  cl::Kernel sum = cl.Kernel(program, "block_sum");
  sum.setArg(0, xb);
  sum.setArg(1, sb);
  sum.setArg(2, n);
  cl.Launch(saxpy, cl::NDRange(global), cl::NDRange(block));
  cl.Launch(sum, cl::NDRange(global), cl::NDRange(block));
  std::vector<float> y_out(n), sums(global / block);
  cl.queue().enqueueReadBuffer(yb, CL_TRUE, 0, n * sizeof(float), y_out.data());
  cl.queue().enqueueReadBuffer(sb, CL_TRUE, 0, sums.size() * sizeof(float), sums.data());
  cl.Finish("runtime check");
  for (cl_uint i = 0; i < n; ++i) ASSERT_EQ(y_out[i], a * x[i] + y[i]) << "saxpy at " << i;
  for (size_t b = 0; b < sums.size(); ++b) {
    double expected = 0;
    for (size_t i = b * block; i < std::min<size_t>(n, (b + 1) * block); ++i) expected += x[i];
    ASSERT_EQ(sums[b], expected) << "block " << b << " of " << block;
  }
}

// `file` (a cache file as ClContext writes it, see context.cpp) with the driver binary replaced
// by noise of the same length and a matching checksum: the envelope passes every check, so the
// driver itself has to reject the binary and the context has to rebuild from source.
std::string ForgedPayload(const std::string& file) {
  const auto u64 = [&](size_t at) {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= uint64_t(static_cast<unsigned char>(file[at + i])) << (8 * i);
    return v;
  };
  const size_t magic = std::string("SDMVS-CLBIN 1\n").size();
  const size_t size_at = magic + 8 + u64(magic);
  const size_t payload_at = size_at + 16;
  std::string noise(u64(size_at), '\0');
  uint32_t state = 12345;
  for (char& c : noise) c = static_cast<char>((state = state * 1664525u + 1013904223u) >> 24);
  std::string forged = file.substr(0, size_at + 8);
  const uint64_t checksum = ocl::Fnv1a64(noise);
  for (int i = 0; i < 8; ++i) forged += static_cast<char>(checksum >> (8 * i));
  EXPECT_EQ(forged.size(), payload_at);
  return forged + noise;
}

TEST(Devices, ListedDevicesDescribeThemselves) {
  const std::vector<DeviceInfo> devices = ListDevices();
  ASSERT_FALSE(devices.empty()) << "this machine has PoCL installed";
  for (const DeviceInfo& d : devices) {
    EXPECT_EQ(d.Id(), std::to_string(d.platform_index) + ":" + std::to_string(d.device_index));
    EXPECT_NE(d.Describe().find(d.opencl_c_version), std::string::npos) << d.Describe();
    EXPECT_NE(d.opencl_c_version.find("OpenCL C"), std::string::npos);
    EXPECT_NE(d.Describe().find(d.name), std::string::npos);
    EXPECT_GT(d.global_memory, 0u);
    EXPECT_GT(d.max_allocation, 0u);
    EXPECT_LE(d.max_allocation, d.global_memory);
    EXPECT_GT(d.compute_units, 0);
    EXPECT_GT(d.max_work_group_size, 0u);
  }
}

TEST(Devices, SelectBySpelling) {
  const std::vector<DeviceInfo> devices = ListDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  const DeviceInfo automatic = SelectDevice("auto");
  bool has_gpu = false, has_cpu = false;
  for (const DeviceInfo& d : devices) has_gpu |= d.type == "gpu", has_cpu |= d.type == "cpu";
  if (has_gpu) {
    EXPECT_EQ(automatic.type, "gpu");
  }
  EXPECT_EQ(SelectDevice(devices.back().Id()).name, devices.back().name);
  if (has_cpu) {
    EXPECT_EQ(SelectDevice("cpu").type, "cpu");
  }
  if (!has_gpu) {
    const std::string message = ErrorOf([] { SelectDevice("gpu"); });
    EXPECT_EQ(message.find("--device gpu: no GPU OpenCL device; found 0:0 " + devices[0].name), 0u)
        << message;
    EXPECT_NE(message.find("Use auto, cpu, gpu or <platform>:<device>"), std::string::npos);
  }
  for (const std::string spec : {"7:3", "bogus", "0:", ":0", "0:0:0", "-1:0", "cpux"}) {
    const std::string message = ErrorOf([&] { SelectDevice(spec); });
    EXPECT_EQ(message.find("--device " + spec + ": "), 0u) << message;
    EXPECT_NE(message.find(devices[0].Id() + " " + devices[0].name), std::string::npos) << message;
    EXPECT_NE(message.find("Use auto, cpu, gpu or <platform>:<device>"), std::string::npos);
  }
}

TEST(Devices, EnvironmentChoosesTestDevices) {
  const std::vector<DeviceInfo> devices = ListDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  const char* old = std::getenv("SDMVS_DEVICES");
  const std::string saved = old ? old : "";
  setenv("SDMVS_DEVICES", "all", 1);
  EXPECT_EQ(DevicesFromEnvironment().size(), devices.size());
  setenv("SDMVS_DEVICES", devices.back().Id().c_str(), 1);
  ASSERT_EQ(DevicesFromEnvironment().size(), 1u);
  EXPECT_EQ(DevicesFromEnvironment()[0].Id(), devices.back().Id());
  unsetenv("SDMVS_DEVICES");
  ASSERT_EQ(DevicesFromEnvironment().size(), 1u);
  EXPECT_EQ(DevicesFromEnvironment()[0].Id(), SelectDevice("auto").Id());
  if (old) setenv("SDMVS_DEVICES", saved.c_str(), 1);
}

TEST(ErrorName, NamesStandardCodes) {
  EXPECT_EQ(ocl::ErrorName(CL_OUT_OF_RESOURCES), "CL_OUT_OF_RESOURCES (-5)");
  EXPECT_EQ(ocl::ErrorName(-54), "CL_INVALID_WORK_GROUP_SIZE (-54)");
  EXPECT_EQ(ocl::ErrorName(-72), "CL_MAX_SIZE_RESTRICTION_EXCEEDED (-72)");
  EXPECT_EQ(ocl::ErrorName(-1001), "CL_PLATFORM_NOT_FOUND_KHR (-1001)");
  EXPECT_EQ(ocl::ErrorName(-25), "unknown OpenCL error (-25)");
  for (int code = -1; code >= -72; --code) {
    if (code <= -20 && code >= -29) continue;  // unassigned range
    EXPECT_EQ(ocl::ErrorName(code).find("CL_"), 0u) << code;
  }
}

TEST(ClContext, DefinesSpecialiseTheProgram) {
  for (const DeviceInfo& device : test::TestDevices()) {
    SCOPED_TRACE(device.Describe());
    ScopedCacheDir cache(test::TempDir());
    ClContext cl(device);
    // Two specialisations of one file must be two programs with their own constants.
    cl::Program& p1 = cl.Program({"runtime_check.cl"}, Options(2.5f, 32));
    cl::Program& p2 = cl.Program({"runtime_check.cl"}, Options(-0.75f, 128));
    EXPECT_NE(p1(), p2());
    EXPECT_EQ(&cl.Program({"runtime_check.cl"}, Options(2.5f, 32)), &p1) << "built once per process";
    EXPECT_EQ(cl.programs_built_from_source(), 2);
    ExpectRuntimeCheckCorrect(cl, p1, 2.5f, 32);
    ExpectRuntimeCheckCorrect(cl, p2, -0.75f, 128);
    EXPECT_EQ(cl.bytes_allocated(), 2 * (2 * 1000 * sizeof(float)) + (32 + 8) * sizeof(float));
    EXPECT_EQ(CheckDevice(device).find("saxpy and block_sum correct"), 0u);
  }
}

TEST(ClContext, BinaryCacheIsReusedAndKeyedByDefines) {
  for (const DeviceInfo& device : test::TestDevices()) {
    SCOPED_TRACE(device.Describe());
    const std::string dir = test::TempDir();
    ScopedCacheDir cache(dir);
    std::string file_a;
    {
      ClContext first(device);
      EXPECT_EQ(first.cache_dir(), dir);
      first.Program({"runtime_check.cl"}, Options(2.5f, 64));
      EXPECT_FALSE(first.last_program_from_cache());
      file_a = first.last_program_cache_file();
      ASSERT_TRUE(fs::is_regular_file(file_a)) << file_a;
      EXPECT_EQ(fs::path(file_a).parent_path(), fs::path(dir));
    }
    ClContext second(device);
    cl::Program& cached = second.Program({"runtime_check.cl"}, Options(2.5f, 64));
    EXPECT_TRUE(second.last_program_from_cache());
    EXPECT_EQ(second.last_program_cache_file(), file_a);
    EXPECT_EQ(second.programs_built_from_source(), 0);
    ExpectRuntimeCheckCorrect(second, cached, 2.5f, 64);  // the cached binary really works

    second.Program({"runtime_check.cl"}, Options(2.5f, 16));
    EXPECT_FALSE(second.last_program_from_cache());
    EXPECT_NE(second.last_program_cache_file(), file_a);
    EXPECT_TRUE(fs::is_regular_file(second.last_program_cache_file()));
    second.ProgramFromSource("__kernel void k(__global int* a) { a[0] = 1; }", "");
    EXPECT_NE(second.last_program_cache_file(), file_a);
    second.Program({"runtime_check.cl"}, Options(2.5f, 64));  // in-process hit
    EXPECT_FALSE(second.last_program_from_cache());
    EXPECT_EQ(second.last_program_cache_file(), file_a);
    size_t files = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
      EXPECT_EQ(entry.path().extension(), ".clbin") << entry.path() << " (temporary left behind?)";
      ++files;
    }
    EXPECT_EQ(files, 3u);
  }
}

TEST(ClContext, CorruptCacheFallsBackToSourceBuild) {
  for (const DeviceInfo& device : test::TestDevices()) {
    SCOPED_TRACE(device.Describe());
    ScopedCacheDir cache(test::TempDir());
    std::string file;
    std::string good;
    {
      ClContext cl(device);
      cl.Program({"runtime_check.cl"}, Options(1.5f, 64));
      file = cl.last_program_cache_file();
      std::ifstream in(file, std::ios::binary);
      good.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    ASSERT_GT(good.size(), 100u);
    std::string flipped = good;
    flipped[flipped.size() / 2 + 37] ^= 0x5a;  // one byte of the driver binary
    const std::vector<std::string> damaged = {"garbage", good.substr(0, good.size() / 2), flipped,
                                              good + "trailing", "", ForgedPayload(good)};
    for (size_t k = 0; k < damaged.size(); ++k) {
      SCOPED_TRACE("damage " + std::to_string(k));
      { std::ofstream(file, std::ios::binary | std::ios::trunc) << damaged[k]; }
      ClContext cl(device);
      cl::Program& program = cl.Program({"runtime_check.cl"}, Options(1.5f, 64));
      EXPECT_FALSE(cl.last_program_from_cache());
      EXPECT_EQ(cl.programs_built_from_source(), 1);
      ExpectRuntimeCheckCorrect(cl, program, 1.5f, 64);
      // The rebuild replaced the damaged file with a good one.
      ClContext again(device);
      again.Program({"runtime_check.cl"}, Options(1.5f, 64));
      EXPECT_TRUE(again.last_program_from_cache());
    }
  }
}

TEST(ClContext, BuildFailureQuotesFileOptionsAndLog) {
  for (const DeviceInfo& device : test::TestDevices()) {
    SCOPED_TRACE(device.Describe());
    ScopedCacheDir cache(test::TempDir());
    ClContext cl(device);
    // runtime_check.cl refuses to build without its defines (#error naming SAXPY_A).
    const std::string message = ErrorOf([&] { cl.Program({"runtime_check.cl"}, "-DBLOCK_SIZE=64"); });
    const std::string first_line = message.substr(0, message.find('\n'));
    EXPECT_EQ(first_line.find("building kernels runtime_check.cl with options '-DBLOCK_SIZE=64' "
                              "failed on " + device.name),
              0u)
        << message;
    EXPECT_NE(first_line.find("CL_BUILD_PROGRAM_FAILURE"), std::string::npos) << message;
    EXPECT_NE(message.find("runtime_check.cl needs -DSAXPY_A"), std::string::npos) << message;
    EXPECT_NE(message.find("runtime_check.cl:"), std::string::npos) << "#line names the file: " << message;

    const std::string syntax = ErrorOf([&] {
      cl.ProgramFromSource("__kernel void k(__global float* a) { a[0] = undeclared_name; }",
                           "-DX=1");
    });
    EXPECT_EQ(syntax.find("building kernels from inline source with options '-DX=1' failed"), 0u)
        << syntax;
    EXPECT_NE(syntax.find("undeclared_name"), std::string::npos) << syntax;
    EXPECT_NE(syntax.find("inline_source.cl:1:"), std::string::npos) << syntax;

    const std::string unknown = ErrorOf([&] { cl.Program({"runtime_check.cl", "nope.cl"}, ""); });
    EXPECT_NE(unknown.find("kernel file 'nope.cl'"), std::string::npos) << unknown;
    EXPECT_NE(unknown.find("runtime_check.cl"), std::string::npos) << "lists known files";
  }
}

TEST(ClContext, KernelAllocationAndLaunchErrorsAreSentences) {
  for (const DeviceInfo& device : test::TestDevices()) {
    SCOPED_TRACE(device.Describe());
    ScopedCacheDir cache(test::TempDir());
    ClContext cl(device);
    cl::Program& program = cl.Program({"runtime_check.cl"}, Options(2.0f, 64));

    const std::string missing = ErrorOf([&] { cl.Kernel(program, "no_such_kernel"); });
    EXPECT_EQ(missing.find("kernel 'no_such_kernel' not found in kernels runtime_check.cl"), 0u)
        << missing;
    EXPECT_NE(missing.find("kernels present: saxpy, block_sum"), std::string::npos) << missing;

    cl::Buffer small = cl.Allocate(4096, "scratch");
    EXPECT_EQ(cl.bytes_allocated(), 4096u);
    const size_t too_big = device.max_allocation + 1;
    const std::string big = ErrorOf([&] { cl.Allocate(too_big, "depth maps of view 3"); });
    EXPECT_EQ(big.find("cannot allocate "), 0u) << big;
    EXPECT_NE(big.find("for depth maps of view 3 on " + device.name), std::string::npos) << big;
    EXPECT_NE(big.find("0.0 MiB in use"), std::string::npos) << big;
    EXPECT_NE(big.find("reduce --max_image_size or --max_src_images"), std::string::npos) << big;
    EXPECT_EQ(big.find('\n'), std::string::npos);
    EXPECT_EQ(cl.bytes_allocated(), 4096u) << "a failed allocation is not counted";
    cl.Release(4096);
    EXPECT_EQ(cl.bytes_allocated(), 0u);
    EXPECT_EQ(cl.peak_bytes_allocated(), 4096u);

    cl::Kernel sum = cl.Kernel(program, "block_sum");
    sum.setArg(0, small);
    sum.setArg(1, small);
    sum.setArg(2, cl_uint(16));
    const std::string uneven = ErrorOf([&] { cl.Launch(sum, cl::NDRange(100), cl::NDRange(64)); });
    EXPECT_EQ(uneven.find("launch of kernel 'block_sum' (global 100, local 64)"), 0u) << uneven;
    // reqd_work_group_size(64) rejects local 32: the driver's error, named.
    const std::string wrong = ErrorOf([&] { cl.Launch(sum, cl::NDRange(64, 2), cl::NDRange(32, 1)); });
    EXPECT_EQ(wrong.find("launch of kernel 'block_sum' (global 64x2, local 32x1)"), 0u) << wrong;
    EXPECT_NE(wrong.find("CL_INVALID_"), std::string::npos) << wrong;
    EXPECT_NE(wrong.find("compiled for local size 64x1x1"), std::string::npos) << wrong;
    cl::Kernel saxpy = cl.Kernel(program, "saxpy");  // arguments never set
    const std::string unset = ErrorOf([&] { cl.Launch(saxpy, cl::NDRange(64), cl::NDRange(64)); });
    EXPECT_NE(unset.find("CL_INVALID_KERNEL_ARGS"), std::string::npos) << unset;
  }
}

}  // namespace
}  // namespace sdmvs
