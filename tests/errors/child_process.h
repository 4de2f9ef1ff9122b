// Helpers of the error catalogue and the kill/resume tests: the sdmvs binary run as a child
// process (environment, a file-size limit, SIGKILL at a chosen moment) and a scan of an output
// folder for anything that must never be visible under a final name.
#pragma once
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/io/colmap_model.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/util/digest.h"
#include "test_support.h"

namespace sdmvs::test {

inline void WriteFileText(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

struct ChildOptions {
  std::string cwd;                            // "" = the test's working folder
  std::map<std::string, std::string> env;     // added to (or replacing in) the environment
  uint64_t max_file_bytes = 0;                // RLIMIT_FSIZE (SIGXFSZ ignored); 0 = none
};

struct Child {
  pid_t pid = -1;
  std::string out_path, err_path;  // the child's stdout and stderr go to these files
};

struct ChildResult {
  int exit_code = -1;  // -1 when killed by a signal
  int signal = 0;
  std::string out, err;
};

// Starts `argv` (argv[0] is the program path). Everything the child needs is prepared before
// fork(), so that only async-signal-safe calls run between fork() and execve() even while
// other threads of the test run.
inline Child StartChild(const std::vector<std::string>& argv, const ChildOptions& options,
                        const std::string& log_prefix) {
  Child child;
  child.out_path = log_prefix + ".stdout";
  child.err_path = log_prefix + ".stderr";
  std::map<std::string, std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry = *e;
    const size_t eq = entry.find('=');
    if (eq != std::string::npos) env[entry.substr(0, eq)] = entry.substr(eq + 1);
  }
  for (const auto& [key, value] : options.env) env[key] = value;
  std::vector<std::string> env_text;
  for (const auto& [key, value] : env) env_text.push_back(key + "=" + value);
  std::vector<char*> envp, args;
  for (std::string& e : env_text) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::vector<std::string> argv_copy = argv;
  for (std::string& a : argv_copy) args.push_back(a.data());
  args.push_back(nullptr);
  const int out = ::open(child.out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int err = ::open(child.err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (out < 0 || err < 0) throw Error("cannot create the child's log files " + log_prefix);
  struct rlimit limit = {static_cast<rlim_t>(options.max_file_bytes),
                         static_cast<rlim_t>(options.max_file_bytes)};
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!options.cwd.empty() && ::chdir(options.cwd.c_str()) != 0) ::_exit(126);
    ::dup2(out, 1);
    ::dup2(err, 2);
    if (options.max_file_bytes > 0) {
      // write() then fails with EFBIG instead of the process being killed by SIGXFSZ; the
      // program sees what it would see on a full disk.
      struct sigaction ignore;
      std::memset(&ignore, 0, sizeof(ignore));
      ignore.sa_handler = SIG_IGN;
      ::sigaction(SIGXFSZ, &ignore, nullptr);
      ::setrlimit(RLIMIT_FSIZE, &limit);
    }
    ::execve(args[0], args.data(), envp.data());
    ::_exit(127);
  }
  ::close(out);
  ::close(err);
  if (pid < 0) throw Error("fork failed");
  child.pid = pid;
  return child;
}

// True while the child has not exited (reaps it when it has; *status gets its wait status).
inline bool ChildRunning(const Child& child, int* status) {
  return ::waitpid(child.pid, status, WNOHANG) == 0;
}

inline ChildResult ResultOf(const Child& child, int status) {
  ChildResult result;
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  result.out = ReadFileText(child.out_path);
  result.err = ReadFileText(child.err_path);
  return result;
}

inline ChildResult WaitChild(const Child& child) {
  int status = 0;
  while (::waitpid(child.pid, &status, 0) < 0 && errno == EINTR) {
  }
  return ResultOf(child, status);
}

inline ChildResult RunChild(const std::vector<std::string>& argv, const ChildOptions& options,
                            const std::string& log_prefix) {
  return WaitChild(StartChild(argv, options, log_prefix));
}

// Why a file visible under a final (non-temporary) name is not a complete file, or "".
// `map_size` = {width, height}: every .bin map must have it (0 = any).
inline std::string IncompleteFileProblem(const std::filesystem::path& path, int map_width = 0,
                                         int map_height = 0) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string name = path.filename().string();
  if (name.find(".tmp.") != std::string::npos) return "temporary file left: " + path.string();
  // The lock of a live run is no output (and is empty for a moment while its holder writes it).
  if (name.rfind(".sdmvs.lock", 0) == 0) return "";
  const uint64_t size = fs::file_size(path, ec);
  if (ec) return "";  // gone meanwhile (renamed over or removed): nothing visible to judge
  if (size == 0) return "zero-length file: " + path.string();
  const std::string ext = path.extension().string();
  try {
    if (ext == ".bin" && path.parent_path().filename() == "sparse") {
      // The COLMAP model of the output folder: the three files read together.
      ReadColmapModel(path.parent_path().string(), "");
    } else if (ext == ".bin") {
      const DenseMap map = ReadDenseMap(path.string());
      if (map_width > 0 && (map.width != map_width || map.height != map_height)) {
        return "map of the wrong size " + std::to_string(map.width) + "x" +
               std::to_string(map.height) + ": " + path.string();
      }
    } else if (ext == ".ply") {
      ReadPly(path.string());
    } else if (ext == ".vis") {
      ReadPlyVisibility(path.string());
    } else if (ext == ".png") {
      if (cv::imread(path.string(), cv::IMREAD_UNCHANGED).empty()) return "unreadable PNG: " + path.string();
    } else if (ext == ".digest") {
      DigestRecord record;
      if (!DigestRecord::Parse(ReadFileText(path.string()), &record)) return "damaged digest record: " + path.string();
    } else if (ext == ".json") {
      const nlohmann::json parsed = nlohmann::json::parse(ReadFileText(path.string()));
      (void)parsed;
    } else if (ext == ".html") {
      const std::string text = ReadFileText(path.string());
      if (text.size() < 8 || text.compare(text.size() - 8, 8, "</html>\n") != 0) {
        return "HTML without its end: " + path.string();
      }
    }
  } catch (const std::exception& e) {
    if (!fs::exists(path, ec)) return "";
    return std::string("incomplete file: ") + e.what();
  }
  return "";
}

// Every problem of the files under `folder` (recursively); empty when the folder is clean
// or absent.
inline std::vector<std::string> IncompleteFiles(const std::string& folder, int map_width = 0,
                                                int map_height = 0) {
  namespace fs = std::filesystem;
  std::vector<std::string> problems;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return problems;
  for (fs::recursive_directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    const std::string problem = IncompleteFileProblem(it->path(), map_width, map_height);
    if (!problem.empty()) problems.push_back(problem);
  }
  return problems;
}

// The regular files under `folder`, relative to it, sorted.
inline std::vector<std::string> FilesUnder(const std::string& folder) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return files;
  for (fs::recursive_directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_regular_file(ec)) files.push_back(fs::relative(it->path(), folder).string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace sdmvs::test
