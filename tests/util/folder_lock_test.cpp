// The output folder's lock (sdmvs/util/folder_lock.h) within one process: flock(2) locks belong
// to open file descriptions, so two Acquire calls conflict here as two processes would. Across
// processes (a live holder, one killed with SIGKILL) tests/errors/catalogue_test.cpp checks it
// through the binary.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "sdmvs/core/error.h"
#include "sdmvs/util/folder_lock.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

using test::ErrorOf;

TEST(FolderLock, ASecondHolderIsRefusedWithTheFirstsPid) {
  const std::string dir = test::TempDir() + "/out";
  {
    const FolderLock first = FolderLock::Acquire(dir, "run");
    EXPECT_TRUE(first.held());
    EXPECT_EQ(first.note(), "");
    const std::string error = ErrorOf([&] { FolderLock::Acquire(dir, "fuse"); });
    EXPECT_NE(error.find("output folder '" + dir + "' is in use by sdmvs run (pid " +
                         std::to_string(::getpid())),
              std::string::npos)
        << error;
    EXPECT_NE(error.find("--output_path"), std::string::npos) << error;
    EXPECT_NE(ErrorOf([&] { FolderLock::Acquire(dir, "depth", 0, 4); }), "") << "a shard waits too";
  }
  EXPECT_FALSE(fs::exists(dir + "/.sdmvs.lock")) << "released and removed";
  EXPECT_TRUE(FolderLock::Acquire(dir, "run").held());
}

// A lock file with a record nobody holds is what a killed run leaves: taken over, with a note.
TEST(FolderLock, AStaleLockIsTakenOver) {
  const std::string dir = test::TempDir();
  std::ofstream(dir + "/.sdmvs.lock") << "pid 999999\nhost elsewhere\ncommand run\nstarted 2026-01-01 00:00:00\n";
  const FolderLock lock = FolderLock::Acquire(dir, "run");
  EXPECT_TRUE(lock.held());
  EXPECT_NE(lock.note().find("took over the lock left by sdmvs run (pid 999999 on host elsewhere"),
            std::string::npos)
      << lock.note();
}

TEST(FolderLock, ShardsOfDisjointViewsShareAFolder) {
  const std::string dir = test::TempDir();
  const FolderLock a = FolderLock::Acquire(dir, "depth", 0, 10);
  const FolderLock b = FolderLock::Acquire(dir, "depth", 10, 20);
  EXPECT_TRUE(a.held() && b.held());
  const std::string same = ErrorOf([&] { FolderLock::Acquire(dir, "depth", 0, 10); });
  EXPECT_NE(same.find("sdmvs depth --views 0:10"), std::string::npos) << same;
  const std::string overlap = ErrorOf([&] { FolderLock::Acquire(dir, "depth", 5, 15); });
  EXPECT_NE(overlap.find("whose views overlap --views 5:15"), std::string::npos) << overlap;
  const std::string whole = ErrorOf([&] { FolderLock::Acquire(dir, "fuse"); });
  EXPECT_NE(whole.find("--views 0:10"), std::string::npos) << whole;
  EXPECT_NE(whole.find("--views 10:20"), std::string::npos) << whole;
}

TEST(FolderLock, AFolderThatCannotBeWrittenIsNamed) {
  const std::string dir = test::TempDir();
  std::ofstream(dir + "/a_file") << "x";
  const std::string error = ErrorOf([&] { FolderLock::Acquire(dir + "/a_file/out", "run"); });
  EXPECT_EQ(error.rfind("cannot write to output folder '" + dir + "/a_file/out'", 0), 0u) << error;
}

}  // namespace
}  // namespace sdmvs
