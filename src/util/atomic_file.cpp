#include "sdmvs/util/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "sdmvs/core/error.h"

namespace fs = std::filesystem;

namespace sdmvs {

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
    if (!out) fail("write failed (disk full or I/O error)");
    out.close();
    if (out.fail()) fail("closing the file failed (disk full or I/O error)");
  }

  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) fail("cannot rename the temporary file: " + ec.message());
}

}  // namespace sdmvs
