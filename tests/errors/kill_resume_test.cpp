// Kill and resume: `sdmvs run` is killed with SIGKILL in the photometric pass, again in a
// geometric pass, and again during fusion; each rerun resumes. The final depth, normal and
// cost maps, the intermediate files and the fused cloud must be byte-identical to those of an
// uninterrupted run with the same seed. While the killed runs are alive, a watcher thread
// checks that every file visible under a final name is complete (maps parse and have the
// view's size, PLY/.vis/PNG/JSON parse).
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <thread>

#include "child_process.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

constexpr int kViews = 5, kWidth = 160, kHeight = 120, kPasses = 3;  // photometric + 2 geometric

// Polls a folder while a child runs and records every file seen incomplete under a final name.
// Files are re-checked only when their inode, size or mtime changed.
class Watcher {
 public:
  explicit Watcher(std::string folder) : folder_(std::move(folder)), thread_([this] { Loop(); }) {}
  ~Watcher() { Stop(); }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  std::vector<std::string> problems() {
    std::lock_guard<std::mutex> lock(mutex_);
    return problems_;
  }
  int checks() const { return checks_; }

 private:
  void Loop() {
    while (!stop_) {
      std::error_code ec;
      if (fs::is_directory(folder_, ec)) {
        for (fs::recursive_directory_iterator it(folder_, ec), end; !ec && it != end; it.increment(ec)) {
          struct stat st;
          const std::string path = it->path().string();
          if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
          if (path.find(".tmp.") != std::string::npos) continue;  // temporary names may be partial
          const auto key = std::make_tuple(st.st_ino, st.st_size, st.st_mtim.tv_sec, st.st_mtim.tv_nsec);
          if (seen_[path] == key) continue;
          const std::string problem = test::IncompleteFileProblem(it->path(), kWidth, kHeight);
          ++checks_;
          if (!problem.empty()) {
            std::lock_guard<std::mutex> lock(mutex_);
            problems_.push_back(problem);
          }
          seen_[path] = key;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(3));
    }
  }

  std::string folder_;
  std::atomic<bool> stop_{false};
  std::atomic<int> checks_{0};
  std::mutex mutex_;
  std::vector<std::string> problems_;
  std::map<std::string, std::tuple<ino_t, off_t, time_t, long>> seen_;
  std::thread thread_;
};

int CountFiles(const std::string& folder, const std::string& suffix) {
  int count = 0;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return 0;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) ++count;
  }
  return count;
}

class KillAndResume : public ::testing::Test {
 protected:
  void SetUp() override {
    SDMVS_SKIP_IF_MISSING(!fs::exists(test::BinaryPath("sdmvs")), "sdmvs is not built");
    SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
    dir_ = test::TempDir();
    SynthOptions synth;
    synth.num_views = kViews;
    synth.width = kWidth;
    synth.height = kHeight;
    synth.supersample = 1;
    synth.gt_surface_points = 100;
    synth.num_sparse_points = 400;
    WriteSyntheticScene(RenderSyntheticScene(synth), dir_ + "/ws");
  }

  std::vector<std::string> Argv(const std::string& out) const {
    return {test::BinaryPath("sdmvs"), "run", "ws", "--output_path", out, "--seed", "7",
            "--PatchMatch.num_iterations", "1", "--PatchMatch.num_geom_passes", std::to_string(kPasses - 1),
            "--PatchMatch.num_geom_iterations", "1", "--clean", "false", "--mesh", "false"};
  }

  // Starts the run into `out`, kills it with SIGKILL as soon as `ready()` holds, and returns
  // whether it was killed (false: it exited first). A watcher checks `out` meanwhile.
  bool RunAndKill(const std::string& out, const std::string& log, const std::function<bool(const test::Child&)>& ready) {
    test::ChildOptions options;
    options.cwd = dir_;
    Watcher watcher(dir_ + "/" + out);
    const test::Child child = test::StartChild(Argv(out), options, dir_ + "/" + log);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(3);
    int status = 0;
    bool killed = false;
    while (std::chrono::steady_clock::now() < deadline) {
      if (!test::ChildRunning(child, &status)) break;
      if (ready(child)) {
        ::kill(child.pid, SIGKILL);
        const test::ChildResult r = test::WaitChild(child);
        killed = r.signal == SIGKILL;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    if (!killed && std::chrono::steady_clock::now() >= deadline) {
      ::kill(child.pid, SIGKILL);
      test::WaitChild(child);
      ADD_FAILURE() << "the run did not reach the kill point in time";
    }
    watcher.Stop();
    for (const std::string& problem : watcher.problems()) ADD_FAILURE() << "seen while running: " << problem;
    watcher_checks_ += watcher.checks();
    return killed;
  }

  std::string dir_;
  int watcher_checks_ = 0;
};

TEST_F(KillAndResume, KilledInTheDepthStageAndInFusionResumesToTheSameResult) {
  const auto start = std::chrono::steady_clock::now();
  test::ChildOptions options;
  options.cwd = dir_;
  const test::ChildResult reference = test::RunChild(Argv("reference"), options, dir_ + "/reference");
  ASSERT_EQ(reference.exit_code, 0) << reference.out << reference.err;
  const double reference_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const std::string out = dir_ + "/resumed";
  const std::string depth_maps = out + "/stereo/depth_maps";
  const std::string intermediate = out + "/stereo/intermediate";
  // 1: in the photometric pass, after some but not all views.
  ASSERT_TRUE(RunAndKill("resumed", "round1", [&](const test::Child&) {
    const int done = CountFiles(depth_maps, ".photometric.bin");
    return done >= 2 && done < kViews;
  })) << "exited before the kill point";
  const int photometric_at_kill = CountFiles(intermediate, ".pass0.bin");
  EXPECT_LT(photometric_at_kill, kViews);
  // 2: in the first geometric pass.
  ASSERT_TRUE(RunAndKill("resumed", "round2", [&](const test::Child&) {
    const int done = CountFiles(intermediate, ".pass1.bin");
    return done >= 2 && done < kViews;
  })) << "exited before the kill point";
  const std::string round2 = test::ReadFileText(dir_ + "/round2.stdout");
  EXPECT_NE(round2.find("skipped: outputs exist"), std::string::npos) << "round 2 resumed nothing:\n" << round2;
  // 3: during fusion, i.e. right after the depth stage reports (its line is flushed).
  bool killed_in_fusion = false;
  for (int attempt = 0; attempt < 3 && !killed_in_fusion; ++attempt) {
    fs::remove(out + "/fused.ply");
    fs::remove(out + "/fused.ply.vis");
    ASSERT_TRUE(RunAndKill("resumed", "round3", [&](const test::Child& child) {
      return test::ReadFileText(child.out_path).find("\ndepth: ") != std::string::npos;
    })) << "exited before the kill point";
    killed_in_fusion = !fs::exists(out + "/fused.ply");
  }
  EXPECT_TRUE(killed_in_fusion) << "fusion always finished before the kill";
  EXPECT_EQ(CountFiles(depth_maps, ".geometric.bin"), kViews) << "the depth stage was complete";
  // 4: to the end.
  const test::ChildResult last = test::RunChild(Argv("resumed"), options, dir_ + "/round4");
  ASSERT_EQ(last.exit_code, 0) << last.out << last.err;
  EXPECT_NE(last.out.find("0 view passes computed, " + std::to_string(kViews * kPasses) + " skipped"),
            std::string::npos)
      << last.out;
  EXPECT_NE(last.out.find("fused.ply: "), std::string::npos) << last.out;

  // Byte-identical to the uninterrupted run: every map, intermediate file, preview, the cloud,
  // the COLMAP workspace files.
  int compared = 0;
  for (const std::string& file : test::FilesUnder(dir_ + "/reference")) {
    // The run's own records: timings (the reports) and the output folder's name (run.info).
    if (file == "sdmvs-report.json" || file == "report.html" || file == "run.info") continue;
    SCOPED_TRACE(file);
    ASSERT_TRUE(fs::exists(out + "/" + file)) << "missing after resume";
    EXPECT_TRUE(test::ReadFileText(dir_ + "/reference/" + file) == test::ReadFileText(out + "/" + file))
        << "differs from the uninterrupted run";
    ++compared;
  }
  // Per view 3 kinds x 2 map sets, the passes, the preview, and the digest records of the passes
  // and of the two map sets; cloud + vis + its record; COLMAP's fusion.cfg, patch-match.cfg and
  // sparse/{cameras,images,points3D}.bin.
  EXPECT_EQ(compared, kViews * (3 * 2 + kPasses + 1 + kPasses + 2) + 3 + 5);
  // The killed runs may leave temporary files (never under a final name); nothing else differs.
  std::vector<std::string> extra;
  for (const std::string& file : test::FilesUnder(out)) {
    if (!fs::exists(dir_ + "/reference/" + file) && file.find(".tmp.") == std::string::npos) extra.push_back(file);
  }
  EXPECT_TRUE(extra.empty()) << extra.size() << " unexpected files, e.g. " << (extra.empty() ? "" : extra[0]);
  for (const std::string& problem : test::IncompleteFiles(out, kWidth, kHeight)) {
    if (problem.find("temporary file left") == std::string::npos) ADD_FAILURE() << problem;
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("kill/resume: %d files byte-identical after kills in pass 0 (%d of %d views done), "
              "pass 1 and fusion; watcher checked %d file versions; reference run %.1f s, test %.1f s\n",
              compared, photometric_at_kill, kViews, watcher_checks_, reference_seconds, total);
}

}  // namespace
}  // namespace sdmvs
