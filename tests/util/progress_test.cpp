// Progress writes "[i/N] label name ... s" lines to stdout (the bar only appears on a TTY,
// which a test's stderr is not) and nothing at all when quiet.
#include <gtest/gtest.h>

#include "sdmvs/util/progress.h"

namespace sdmvs {
namespace {

TEST(Progress, OneLinePerItem) {
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  Progress progress(3, "depth");
  progress.Done("a.png", 1.234);
  progress.Done("b.png", 0.5, "12345 px");
  progress.Done("c.png", 10);
  progress.Finish();
  const std::string out = testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(out,
            "[1/3] depth a.png ... 1.23 s\n"
            "[2/3] depth b.png ... 0.50 s  12345 px\n"
            "[3/3] depth c.png ... 10.00 s\n");
  EXPECT_EQ(err, "");
}

TEST(Progress, NoLabel) {
  testing::internal::CaptureStdout();
  Progress progress(1, "");
  progress.Done("x", 0.001);
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "[1/1] x ... 0.00 s\n");
}

TEST(Progress, QuietPrintsNothing) {
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  Progress progress(2, "fuse", /*quiet=*/true);
  progress.Done("a", 1);
  progress.Done("b", 1);
  progress.Finish();
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace sdmvs
