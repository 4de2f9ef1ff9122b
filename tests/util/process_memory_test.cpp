// The peak resident set grows by what the process touches, and a reset brings it back down.
#include <gtest/gtest.h>

#include <cstring>
#include <memory>

#include "sdmvs/util/process_memory.h"

namespace sdmvs {
namespace {

TEST(ProcessMemory, PeakFollowsTouchedMemory) {
  const uint64_t before = PeakResidentBytes();
  if (before == 0) GTEST_SKIP() << "no /proc/self/status";
  constexpr size_t kBytes = 64u << 20;
  uint64_t with_block = 0;
  {
    std::unique_ptr<char[]> block(new char[kBytes]);
    std::memset(block.get(), 1, kBytes);  // touched pages count, allocated ones do not
    with_block = PeakResidentBytes();
    EXPECT_GE(with_block, before + kBytes * 9 / 10);
  }
  if (!ResetPeakResidentBytes()) GTEST_SKIP() << "the kernel refuses clear_refs";
  // The reset goes down to the current resident set. How far that is below the peak depends on
  // the allocator (glibc unmaps the block; ASan keeps freed memory in quarantine), so only the
  // direction is checked.
  EXPECT_LE(PeakResidentBytes(), with_block);
}

}  // namespace
}  // namespace sdmvs
