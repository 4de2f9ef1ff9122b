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
#ifdef __SANITIZE_ADDRESS__
  // ASan keeps freed memory in its quarantine, so the block stays resident and the reset has
  // nothing to take back (measured: the peak after the reset was 45 KB above the one before).
  GTEST_SKIP() << "ASan's quarantine keeps the freed block resident";
#else
  // glibc returns a block this large to the kernel on delete, so the reset peak drops below it.
  EXPECT_LT(PeakResidentBytes(), with_block - kBytes / 2);
#endif
}

}  // namespace
}  // namespace sdmvs
