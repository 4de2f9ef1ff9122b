// One libFuzzer target, compiled once per reader with SDMVS_FUZZ_TARGET set to its name (see
// fuzz/CMakeLists.txt). sdmvs::Error is the expected answer to bad input; anything else that
// leaves the reader aborts, which libFuzzer reports as a crash.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_targets.h"
#include "sdmvs/core/error.h"

#ifndef SDMVS_FUZZ_TARGET
#error "SDMVS_FUZZ_TARGET must name the target"
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const sdmvs::fuzz::FuzzTarget* target = [] {
    const sdmvs::fuzz::FuzzTarget* t = sdmvs::fuzz::FindTarget(SDMVS_FUZZ_TARGET);
    if (!t) {
      std::fprintf(stderr, "no fuzz target named %s\n", SDMVS_FUZZ_TARGET);
      std::abort();
    }
    return t;
  }();
  try {
    target->read(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const sdmvs::Error&) {
    // A clean rejection of bad input.
  }
  return 0;
}
