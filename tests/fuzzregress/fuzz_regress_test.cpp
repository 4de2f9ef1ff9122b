// Every input the fuzzers found a bug with (tests/fuzz_corpus/<target>/) is fed again to the
// same reader as in fuzz/fuzz_targets.h: it must read or throw sdmvs::Error, never crash,
// hang or throw anything else (under the asan preset, a sanitizer report fails the run too).
// The seed corpus (fuzz/seeds/<target>/) is valid by construction and must read cleanly.
// As under libFuzzer, a single allocation over 256 MiB and 10 s for one input count as
// failures, so that a reader that trusts a count from the file fails here in a normal build
// too, not only under the fuzzer's limits.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <sstream>

#include "fuzz_targets.h"
#include "sdmvs/core/error.h"

namespace fs = std::filesystem;

// Every input here is a few KiB; a reader bounded by its input's size never asks for this.
constexpr size_t kMaxAllocationBytes = size_t{256} << 20;

// Every replaceable form except the over-aligned ones (which keep the runtime's own pair), so
// that each new is freed by the matching delete (ASan checks that).
void* CappedAllocate(size_t size) noexcept {
  return size > kMaxAllocationBytes ? nullptr : std::malloc(size ? size : 1);
}
void* operator new(size_t size) {
  if (void* p = CappedAllocate(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t size) { return operator new(size); }
void* operator new(size_t size, const std::nothrow_t&) noexcept { return CappedAllocate(size); }
void* operator new[](size_t size, const std::nothrow_t&) noexcept { return CappedAllocate(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace sdmvs {
namespace {

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<fs::path> FilesIn(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().filename().string()[0] != '.') {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

namespace fuzz {
// gtest prints the parameter by its name, not as bytes.
void PrintTo(const FuzzTarget& target, std::ostream* os) { *os << target.name; }
}  // namespace fuzz

namespace {

// A hang is reported by SIGALRM: the handler names the input and ends the process.
char g_current_input[4096];
void OnAlarm(int) {
  const char prefix[] = "\nfuzz regression input took over 10 s (hang): ";
  (void)!write(2, prefix, sizeof(prefix) - 1);
  (void)!write(2, g_current_input, std::strlen(g_current_input));
  (void)!write(2, "\n", 1);
  _exit(1);
}

// Reads `file` with the target's reader; returns "" on success, the Error's message prefixed
// with "Error: ", or fails the test for anything else.
std::string ReadInput(const fuzz::FuzzTarget& target, const fs::path& file) {
  std::snprintf(g_current_input, sizeof(g_current_input), "%s", file.c_str());
  std::signal(SIGALRM, OnAlarm);
  alarm(10);
  std::string result;
  try {
    target.read(Slurp(file));
  } catch (const Error& e) {
    result = std::string("Error: ") + e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw " << typeid(e).name() << " instead of sdmvs::Error: " << e.what();
    result = "other exception";
  }
  alarm(0);
  return result;
}

class FuzzRegress : public ::testing::TestWithParam<fuzz::FuzzTarget> {};

TEST_P(FuzzRegress, FoundInputsReadOrThrowError) {
  const fs::path dir = fs::path(SDMVS_SOURCE_DIR) / "tests" / "fuzz_corpus" / GetParam().name;
  int rejected = 0, accepted = 0;
  for (const fs::path& file : FilesIn(dir)) {
    SCOPED_TRACE(file.string());
    const std::string result = ReadInput(GetParam(), file);
    if (result.empty()) {
      ++accepted;
    } else if (result.rfind("Error: ", 0) == 0) {
      // The message is one line (the CLI prints it as such).
      EXPECT_EQ(result.find('\n'), std::string::npos) << result;
      ++rejected;
    }
  }
  std::printf("%s: %d regression inputs, %d rejected with sdmvs::Error, %d read\n",
              GetParam().name, rejected + accepted, rejected, accepted);
}

TEST_P(FuzzRegress, SeedsRead) {
  const fs::path dir = fs::path(SDMVS_SOURCE_DIR) / "fuzz" / "seeds" / GetParam().name;
  const std::vector<fs::path> files = FilesIn(dir);
  EXPECT_FALSE(files.empty()) << "no seeds in " << dir;
  for (const fs::path& file : files) EXPECT_EQ(ReadInput(GetParam(), file), "") << file;
}

INSTANTIATE_TEST_SUITE_P(Readers, FuzzRegress, ::testing::ValuesIn(fuzz::Targets()),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace sdmvs
