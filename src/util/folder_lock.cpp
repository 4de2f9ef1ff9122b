#include "sdmvs/util/folder_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <sstream>
#include <utility>

#include "sdmvs/core/error.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

constexpr const char* kLockName = ".sdmvs.lock";
constexpr const char* kShardPrefix = ".sdmvs.lock.views-";

// Who holds (or held) a lock file: what its holder wrote into it.
struct Holder {
  std::string pid, host, command, views, started;

  bool empty() const { return pid.empty(); }
  std::string Describe() const {
    std::string text = "sdmvs " + (command.empty() ? std::string("run") : command);
    if (!views.empty()) text += " --views " + views;
    text += " (pid " + (pid.empty() ? std::string("?") : pid);
    if (!host.empty()) text += " on host " + host;
    if (!started.empty()) text += ", started " + started;
    return text + ")";
  }
};

std::string HostName() {
  char host[256] = {};
  if (::gethostname(host, sizeof(host) - 1) != 0) return "";
  return host;
}

std::string Now() {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%d %H:%M:%S", &local);
  return text;
}

std::string ReadAll(int fd) {
  std::string text;
  char buffer[512];
  off_t offset = 0;
  for (;;) {
    const ssize_t n = ::pread(fd, buffer, sizeof(buffer), offset);
    if (n <= 0) break;
    text.append(buffer, static_cast<size_t>(n));
    offset += n;
    if (text.size() > 4096) break;  // a record is a few lines
  }
  return text;
}

Holder ParseHolder(const std::string& text) {
  Holder holder;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    const size_t space = line.find(' ');
    if (space == std::string::npos) continue;
    const std::string key = line.substr(0, space), value = line.substr(space + 1);
    if (key == "pid") holder.pid = value;
    else if (key == "host") holder.host = value;
    else if (key == "command") holder.command = value;
    else if (key == "views") holder.views = value;
    else if (key == "started") holder.started = value;
  }
  return holder;
}

std::string Record(const std::string& command, const std::string& views) {
  std::string text = "pid " + std::to_string(::getpid()) + "\nhost " + HostName() + "\ncommand " +
                     command + "\n";
  if (!views.empty()) text += "views " + views + "\n";
  return text + "started " + Now() + "\n";
}

void WriteRecord(int fd, const std::string& record) {
  if (::ftruncate(fd, 0) != 0) return;  // the record is informational; the flock is the lock
  const ssize_t written = ::pwrite(fd, record.data(), record.size(), 0);
  (void)written;
}

[[noreturn]] void ThrowCannotWrite(const std::string& folder, int code) {
  std::string message = "cannot write to output folder '" + folder + "': " + std::strerror(code);
  if (code == EROFS || code == EACCES || code == EPERM) {
    message += "; the outputs go into the workspace unless --output_path names a writable folder";
  }
  throw Error(message);
}

enum class Outcome { kAcquired, kBusy, kUnsupported };

// Opens (creating) `path` and flocks it with `mode` without waiting. kAcquired: *fd holds the
// lock and *previous what the file said before; kBusy: another process holds it and *previous
// is its record; kUnsupported: the file system has no locks (*fd closed).
Outcome TryLock(const std::string& folder, const std::string& path, int mode, int* fd,
                std::string* previous) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    *fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (*fd < 0) ThrowCannotWrite(folder, errno);
    if (::flock(*fd, mode | LOCK_NB) != 0) {
      const int code = errno;
      *previous = ReadAll(*fd);
      ::close(*fd);
      *fd = -1;
      if (code == EWOULDBLOCK) return Outcome::kBusy;
      if (code == ENOLCK || code == EOPNOTSUPP || code == ENOSYS) return Outcome::kUnsupported;
      throw Error("cannot lock output folder '" + folder + "' (" + path + "): " + std::strerror(code));
    }
    // A holder that releases unlinks the file; a lock on the unlinked file guards nothing.
    struct stat held{}, named{};
    if (::fstat(*fd, &held) == 0 && ::stat(path.c_str(), &named) == 0 &&
        held.st_ino == named.st_ino && held.st_dev == named.st_dev) {
      *previous = ReadAll(*fd);
      return Outcome::kAcquired;
    }
    ::close(*fd);
    *fd = -1;
  }
  throw Error("cannot lock output folder '" + folder + "': its lock file " + path +
              " keeps being replaced");
}

bool ParseRange(const std::string& text, int* begin, int* end) {
  const size_t colon = text.find(':');
  if (colon == std::string::npos) return false;
  try {
    *begin = std::stoi(text.substr(0, colon));
    *end = std::stoi(text.substr(colon + 1));
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

// Live shard holders of `folder` other than `own_path`; removes the files of dead ones.
std::vector<Holder> LiveShards(const std::string& folder, const std::string& own_path) {
  std::vector<Holder> live;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(kShardPrefix, 0) != 0 || entry.path().string() == own_path) continue;
    const int fd = ::open(entry.path().c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      // Not held: its shard was killed. Unlinking while holding it keeps the rule that a held
      // lock file is the one the name points at.
      ::unlink(entry.path().c_str());
    } else {
      live.push_back(ParseHolder(ReadAll(fd)));
    }
    ::close(fd);
  }
  return live;
}

[[noreturn]] void ThrowInUse(const std::string& folder, const std::string& by) {
  throw Error("output folder '" + folder + "' is in use by " + by +
              ": wait for it to end, or give this run another --output_path");
}

std::string DescribeAll(const std::vector<Holder>& holders) {
  std::string text;
  for (size_t i = 0; i < holders.size(); ++i) text += (i > 0 ? ", " : "") + holders[i].Describe();
  return text;
}

std::string TakeOverNote(const Holder& previous) {
  return "took over the lock left by " + previous.Describe() +
         ", which ended without releasing it (killed?)";
}

}  // namespace

FolderLock FolderLock::Acquire(const std::string& folder_in, const std::string& command,
                               int view_begin, int view_end) {
  const std::string folder = folder_in.empty() ? std::string(".") : folder_in;
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) ThrowCannotWrite(folder, ec.value());
  FolderLock lock;
  lock.folder_path_ = (fs::path(folder) / kLockName).string();
  lock.exclusive_ = view_end < 0;
  std::string previous;
  const Outcome outcome =
      TryLock(folder, lock.folder_path_, lock.exclusive_ ? LOCK_EX : LOCK_SH, &lock.folder_fd_, &previous);
  if (outcome == Outcome::kUnsupported) {
    lock.note_ = "the file system of '" + folder +
                 "' does not support locks: nothing stops a second run from writing there too";
    return lock;
  }
  if (outcome == Outcome::kBusy) {
    const Holder holder = ParseHolder(previous);
    if (!holder.empty()) ThrowInUse(folder, holder.Describe());
    const std::vector<Holder> shards = LiveShards(folder, "");
    ThrowInUse(folder, shards.empty() ? std::string("another sdmvs run") : DescribeAll(shards));
  }
  // Acquired. A record left in the folder lock file belongs to a whole-folder holder that never
  // released it: every holder that ends normally removes its record.
  const Holder stale = ParseHolder(previous);
  if (!stale.empty()) lock.note_ = TakeOverNote(stale);
  if (lock.exclusive_) {
    WriteRecord(lock.folder_fd_, Record(command, ""));
    // Shards that died leave their files; a live one would have kept the folder lock shared.
    LiveShards(folder, "");
    return lock;
  }
  if (!stale.empty()) WriteRecord(lock.folder_fd_, "");

  const std::string views = std::to_string(view_begin) + ":" + std::to_string(view_end);
  lock.shard_path_ = (fs::path(folder) / (std::string(kShardPrefix) + std::to_string(view_begin) +
                                          "-" + std::to_string(view_end)))
                         .string();
  std::string shard_previous;
  if (TryLock(folder, lock.shard_path_, LOCK_EX, &lock.shard_fd_, &shard_previous) == Outcome::kBusy) {
    lock.shard_path_.clear();  // not ours: Release must leave it
    ThrowInUse(folder, ParseHolder(shard_previous).Describe());
  }
  WriteRecord(lock.shard_fd_, Record(command, views));
  for (const Holder& other : LiveShards(folder, lock.shard_path_)) {
    int begin = 0, end = 0;
    if (!ParseRange(other.views, &begin, &end) || (begin < view_end && view_begin < end)) {
      ThrowInUse(folder, other.Describe() + ", whose views overlap --views " + views);
    }
  }
  return lock;
}

FolderLock::FolderLock(FolderLock&& other) noexcept { *this = std::move(other); }

FolderLock& FolderLock::operator=(FolderLock&& other) noexcept {
  if (this != &other) {
    Release();
    folder_fd_ = std::exchange(other.folder_fd_, -1);
    shard_fd_ = std::exchange(other.shard_fd_, -1);
    exclusive_ = other.exclusive_;
    folder_path_ = std::move(other.folder_path_);
    shard_path_ = std::move(other.shard_path_);
    note_ = std::move(other.note_);
  }
  return *this;
}

FolderLock::~FolderLock() { Release(); }

void FolderLock::Release() {
  // Unlink before unlocking: a process that opened the old file then finds that its lock is
  // on an unlinked file and starts over (TryLock).
  if (shard_fd_ >= 0) {
    ::unlink(shard_path_.c_str());
    ::close(shard_fd_);
    shard_fd_ = -1;
  }
  if (folder_fd_ >= 0) {
    if (exclusive_ || ::flock(folder_fd_, LOCK_EX | LOCK_NB) == 0) ::unlink(folder_path_.c_str());
    ::close(folder_fd_);
    folder_fd_ = -1;
  }
}

}  // namespace sdmvs
