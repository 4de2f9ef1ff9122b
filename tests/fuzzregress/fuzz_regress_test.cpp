// Every input the fuzzers found a bug with (tests/fuzz_corpus/<target>/) is fed again to the
// same reader as in fuzz/fuzz_targets.h: it must read or throw sdmvs::Error, never crash,
// hang or throw anything else (under the asan preset, a sanitizer report fails the run too).
// The seed corpus (fuzz/seeds/<target>/) is valid by construction and must read cleanly.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fuzz_targets.h"
#include "sdmvs/core/error.h"

namespace fs = std::filesystem;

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

class FuzzRegress : public ::testing::TestWithParam<fuzz::FuzzTarget> {};

TEST_P(FuzzRegress, FoundInputsReadOrThrowError) {
  const fs::path dir = fs::path(SDMVS_SOURCE_DIR) / "tests" / "fuzz_corpus" / GetParam().name;
  int rejected = 0, accepted = 0;
  for (const fs::path& file : FilesIn(dir)) {
    SCOPED_TRACE(file.string());
    try {
      GetParam().read(Slurp(file));
      ++accepted;
    } catch (const Error& e) {
      // The message is one line (the CLI prints it as such).
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
      ++rejected;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "threw " << typeid(e).name() << " instead of sdmvs::Error: " << e.what();
    }
  }
  std::printf("%s: %d regression inputs, %d rejected with sdmvs::Error, %d read\n",
              GetParam().name, rejected + accepted, rejected, accepted);
}

TEST_P(FuzzRegress, SeedsRead) {
  const fs::path dir = fs::path(SDMVS_SOURCE_DIR) / "fuzz" / "seeds" / GetParam().name;
  const std::vector<fs::path> files = FilesIn(dir);
  EXPECT_FALSE(files.empty()) << "no seeds in " << dir;
  for (const fs::path& file : files) {
    EXPECT_NO_THROW(GetParam().read(Slurp(file))) << file;
  }
}

INSTANTIATE_TEST_SUITE_P(Readers, FuzzRegress, ::testing::ValuesIn(fuzz::Targets()),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace sdmvs
