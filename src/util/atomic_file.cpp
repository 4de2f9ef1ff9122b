#include "sdmvs/util/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "sdmvs/core/error.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

// Why the last write failed, from errno when the C library left one ("File too large", "No
// space left on device"), else the usual suspects.
std::string WriteError() {
  const int code = errno;
  if (code == 0) return "disk full or I/O error";
  return std::string(std::strerror(code)) + (code == ENOSPC || code == EFBIG || code == EDQUOT ? "" : "; disk full or I/O error?");
}

}  // namespace

void WriteFileAtomically(const std::string& path,
                         const std::function<void(std::ostream&)>& write) {
  Require(!path.empty(), "cannot write a file with an empty name");
  // Host and pid: ranks of an MPI job on different nodes (often containers with equal pids)
  // may write the same file (the kernel cache) on a shared file system at the same time.
  char host[256] = {};
  if (::gethostname(host, sizeof(host) - 1) != 0) host[0] = '\0';
  const std::string tmp = path + ".tmp." + host + "." + std::to_string(::getpid());
  auto fail = [&](const std::string& why) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw Error("cannot write '" + path + "': " + why);
  };

  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) fail("cannot create folder '" + parent.string() + "': " + ec.message());
  }

  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) fail(std::string("cannot open temporary file: ") + std::strerror(errno));
    errno = 0;  // so that a failing write() below leaves its reason
    try {
      write(out);
    } catch (const std::exception& e) {
      out.close();
      fail(e.what());
    } catch (...) {
      out.close();
      fail("unknown exception while writing");
    }
    out.flush();
    if (!out) fail("write failed (" + WriteError() + ")");
    out.close();
    if (out.fail()) fail("closing the file failed (" + WriteError() + ")");
  }

  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) fail("cannot rename the temporary file: " + ec.message());
}

void CheckFolderWritable(const std::string& folder) {
  const std::string where = folder.empty() ? std::string(".") : folder;
  std::error_code ec;
  fs::create_directories(where, ec);
  if (ec) throw Error("cannot write to output folder '" + where + "': " + ec.message());
  const std::string probe = (fs::path(where) / (".sdmvs-probe.tmp." + std::to_string(::getpid()))).string();
  errno = 0;
  bool ok = false;
  {
    std::ofstream out(probe, std::ios::binary | std::ios::trunc);
    if (out) {
      out << "sdmvs";
      out.close();
      ok = !out.fail();
    }
  }
  const std::string why = errno != 0 ? std::strerror(errno) : "cannot create a file there";
  fs::remove(probe, ec);
  if (!ok) throw Error("cannot write to output folder '" + where + "': " + why);
}

}  // namespace sdmvs
