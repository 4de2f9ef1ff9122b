// FolderLock: one run at a time in an output folder (DESIGN §5). Two runs writing the same
// folder would interleave their outputs (the last rename wins file by file), so a run holds
// <folder>/.sdmvs.lock for its lifetime and a second one stops with a one-line error naming the
// holder's pid and host.
//
// The lock is a flock(2) on that file, which the kernel drops when the holder exits in any way
// (kill -9 and the OOM killer included): a file left by a killed run is not locked, and the next
// run takes it over. Shards of the depth stage (--views i:j, possibly on several machines
// sharing the folder) hold the folder lock shared and each its own range exclusively
// (.sdmvs.lock.views-i-j), so shards of disjoint ranges run side by side while overlapping
// ranges and a whole-folder run are refused.
#pragma once
#include <string>
#include <vector>

namespace sdmvs {

class FolderLock {
 public:
  // Takes the lock on `folder` (created if missing) for `command` (e.g. "run", named in the
  // holder record). view_end < 0: the whole folder; else the shard of views
  // [view_begin, view_end). Throws Error naming the folder when it is in use or cannot be
  // written.
  static FolderLock Acquire(const std::string& folder, const std::string& command,
                            int view_begin = 0, int view_end = -1);

  FolderLock() = default;
  FolderLock(FolderLock&& other) noexcept;
  FolderLock& operator=(FolderLock&& other) noexcept;
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  ~FolderLock();  // releases; removes the lock files nobody else holds

  bool held() const { return folder_fd_ >= 0; }
  // What Acquire found: "" or e.g. "took over the lock of pid 123 on host h (`sdmvs run`,
  // not running any more)", for the banner.
  const std::string& note() const { return note_; }

 private:
  void Release();

  int folder_fd_ = -1;        // the folder lock file, LOCK_EX or LOCK_SH
  int shard_fd_ = -1;         // the shard's own file, LOCK_EX; -1 for a whole-folder lock
  bool exclusive_ = false;
  std::string folder_path_;   // <folder>/.sdmvs.lock
  std::string shard_path_;    // <folder>/.sdmvs.lock.views-i-j
  std::string note_;
};

}  // namespace sdmvs
