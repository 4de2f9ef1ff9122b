// Scale-out: the same bytes at any scale, and faults that end the job clearly.
//  * A plain single-process `sdmvs run` on a small synthetic scene (6 views, 160x120) is the
//    reference. `mpirun -np 1`, `-np 2`, `-np 4` and `--views` shards run in rounds must write
//    byte-identical depth, normal, cost, intermediate maps and previews, and a byte-identical
//    fused.ply + fused.ply.vis (the RNG is keyed by seed, view, pixel and iteration; fusion
//    merges in view order).
//  * The two-phase fusion that runs across ranks equals the one-pass FuseDepthMaps, also where
//    many pixels are consumed (min_consistent 1).
//  * A worker killed with SIGKILL ends the job (no hang) with a one-line message; a rerun
//    skips exactly the view passes whose outputs were complete and ends with the same bytes.
//  * A stopped (silent) worker is named after --mpi_timeout; a failing view ends the job with
//    one line naming the view and the rank, without an abort.
// The MPI tests skip when sdmvs was built without MPI or mpirun is absent. As root (CI
// containers) mpirun needs --allow-run-as-root; --oversubscribe lets 4 ranks share 2 cores.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "sdmvs/dist/cluster.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/fusion/fusion.h"
#include "sdmvs/mvs/fusion/fusion_candidates.h"
#include "test_support.h"

extern char** environ;

namespace fs = std::filesystem;

namespace sdmvs {
namespace {

using Clock = std::chrono::steady_clock;

// Small enough for 2 shared cores (each run ~10 s of CPU), large enough that 4 ranks all get
// views and that a kill lands while work is left.
#define SDMVS_TEST_DEPTH_OPTIONS                                               \
  "--seed 7 --PatchMatch.num_iterations 2 --PatchMatch.num_geom_iterations 1 " \
  "--PatchMatch.window_radius 3"
const char kDepthOptions[] = SDMVS_TEST_DEPTH_OPTIONS;  // all but num_geom_passes
const char kRunOptions[] =
    "--clean false --mesh false --PatchMatch.num_geom_passes 1 " SDMVS_TEST_DEPTH_OPTIONS;
constexpr int kNumViews = 6;
constexpr int kNumPasses = 2;  // photometric + 1 geometric

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string Quote(const std::string& text) { return "'" + text + "'"; }

// mpirun as a shell prefix. The vader single-copy mechanism needs ptrace rights that
// containers often lack; our messages are small (eager) anyway.
std::string Mpirun(int ranks) {
  return "OMPI_MCA_btl_vader_single_copy_mechanism=none timeout 300 mpirun "
         "--allow-run-as-root --oversubscribe -np " +
         std::to_string(ranks) + " ";
}

bool HaveMpirun() { return std::system("command -v mpirun >/dev/null 2>&1") == 0; }

struct Result {
  int code = -1;
  std::string out, err;
};

// Runs `command` through the shell with stdout and stderr to files in `dir`.
Result Shell(const std::string& command, const std::string& dir, const std::string& name) {
  const std::string out = dir + "/" + name + ".out", err = dir + "/" + name + ".err";
  Result r;
  r.code = test::RunCommand("(" + command + " >" + Quote(out) + " 2>" + Quote(err) + ")", nullptr);
  r.out = ReadText(out);
  r.err = ReadText(err);
  return r;
}

// A background shell command, for the fault tests.
class Background {
 public:
  Background(const std::string& command, const std::string& dir, const std::string& name)
      : out_(dir + "/" + name + ".out"), err_(dir + "/" + name + ".err") {
    const std::string full = "exec " + command + " >" + Quote(out_) + " 2>" + Quote(err_);
    const char* argv[] = {"/bin/sh", "-c", full.c_str(), nullptr};
    if (posix_spawn(&pid_, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) {
      pid_ = -1;
    }
  }
  ~Background() {
    if (pid_ > 0 && !done_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  bool started() const { return pid_ > 0; }
  bool Running() {
    if (done_) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      done_ = true;
      code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    return !done_;
  }
  // Waits up to `seconds`; false when it is still running then.
  bool Wait(double seconds) {
    const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(seconds));
    while (Running()) {
      if (Clock::now() > end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return true;
  }
  int code() const { return code_; }
  std::string err() const { return ReadText(err_); }
  std::string out() const { return ReadText(out_); }

 private:
  std::string out_, err_;
  pid_t pid_ = -1;
  bool done_ = false;
  int code_ = -1;
};

// The process of rank `rank` of the job whose environment holds SDMVS_TEST_JOB=tag.
pid_t FindRank(const std::string& tag, int rank) {
  const std::string want_tag = "SDMVS_TEST_JOB=" + tag;
  const std::string want_rank = "OMPI_COMM_WORLD_RANK=" + std::to_string(rank);
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string environment = ReadText(entry.path().string() + "/environ");
    bool has_tag = false, has_rank = false;
    std::istringstream vars(environment);
    std::string var;
    while (std::getline(vars, var, '\0')) {
      has_tag = has_tag || var == want_tag;
      has_rank = has_rank || var == want_rank;
    }
    if (has_tag && has_rank) return static_cast<pid_t>(std::stol(name));
  }
  return -1;
}

// Names of the complete view passes: the intermediate map is the last file a pass writes.
std::set<std::string> CompletePasses(const std::string& output) {
  std::set<std::string> done;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(output + "/stereo/intermediate", ec)) {
    const std::string file = e.path().filename().string();
    if (file.find(".tmp.") != std::string::npos || !IsValidDenseMap(e.path().string())) continue;
    // <view>.pass<p>.bin
    const size_t at = file.rfind(".pass");
    done.insert(file.substr(0, at) + " pass " + file.substr(at + 5, file.size() - at - 9));
  }
  return done;
}

// Every output of `a` and `b` (maps, previews, fused cloud) has the same bytes; "" or the first
// difference. Temporary files a killed rank left behind do not count.
std::string CompareOutputs(const std::string& a, const std::string& b) {
  auto list = [](const std::string& root) {
    std::set<std::string> files;
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(root + "/stereo", ec);
         it != fs::recursive_directory_iterator(); ++it) {
      const std::string rel = fs::relative(it->path(), root).string();
      if (it->is_regular_file() && rel.find(".tmp.") == std::string::npos) files.insert(rel);
    }
    for (const char* name : {"fused.ply", "fused.ply.vis"}) {
      if (fs::exists(root + "/" + name)) files.insert(name);
    }
    return files;
  };
  const std::set<std::string> fa = list(a), fb = list(b);
  if (fa != fb) {
    return "different files: " + std::to_string(fa.size()) + " in " + a + ", " +
           std::to_string(fb.size()) + " in " + b;
  }
  if (fa.count("fused.ply") == 0) return "no fused.ply in " + a;
  if (fa.size() < kNumViews * (3 * 2 + kNumPasses + 1) + 2) {
    return "only " + std::to_string(fa.size()) + " files in " + a;
  }
  for (const std::string& rel : fa) {
    if (ReadText(a + "/" + rel) != ReadText(b + "/" + rel)) return "bytes differ: " + rel;
  }
  return "";
}

nlohmann::json Report(const std::string& output) {
  return nlohmann::json::parse(ReadText(output + "/sdmvs-report.json"));
}

// The scene and the plain single-process run, made once per build: the tests run as separate
// processes under ctest, so the result is kept on disk (a lock serialises its making, a marker
// newer than both programs says it is complete).
struct Reference {
  std::string scene;
  std::string plain;
};

const Reference& SharedReference() {
  static const Reference reference = [] {
    Reference r;
    const fs::path root = fs::path(SDMVS_BINARY_DIR) / "test-tmp" / "Dist.reference";
    fs::create_directories(root);
    r.scene = (root / "scene").string();
    r.plain = (root / "plain").string();
    const int lock = open((root / "lock").c_str(), O_CREAT | O_RDWR, 0644);
    if (lock >= 0) flock(lock, LOCK_EX);
    const fs::path marker = root / "complete";
    const std::string recipe = std::string(kRunOptions) + " | 6 views 160x120 seed 5";
    bool fresh = fs::exists(marker) && ReadText(marker.string()) == recipe;
    for (const char* app : {"sdmvs", "sdmvs-synth"}) {
      std::error_code ec;
      fresh = fresh &&
              fs::last_write_time(test::BinaryPath(app), ec) <= fs::last_write_time(marker, ec);
    }
    if (!fresh) {
      fs::remove_all(r.scene);
      fs::remove_all(r.plain);
      fs::remove(marker);
      std::string output;
      const int synth =
          test::RunCommand(Quote(test::BinaryPath("sdmvs-synth")) + " " + Quote(r.scene) +
                               " --num_views 6 --width 160 --height 120 --seed 5 --quiet",
                           &output);
      if (synth != 0) throw Error("sdmvs-synth failed: " + output);
      const int run =
          test::RunCommand(Quote(test::BinaryPath("sdmvs")) + " run " + Quote(r.scene) +
                               " --output_path " + Quote(r.plain) + " " + kRunOptions + " --quiet",
                           &output);
      if (run != 0) throw Error("plain sdmvs run failed: " + output);
      std::ofstream(marker) << recipe;
    }
    if (lock >= 0) close(lock);
    return r;
  }();
  return reference;
}

class Dist : public ::testing::Test {
 protected:
  void SetUp() override {
    SDMVS_SKIP_IF_MISSING(!fs::exists(test::BinaryPath("sdmvs")) || !fs::exists(test::BinaryPath("sdmvs-synth")), "sdmvs / sdmvs-synth not built");
    SDMVS_SKIP_IF_MISSING(test::TestDevices().empty(), "no OpenCL device");
    dir_ = test::TempDir();
  }
  std::string Sdmvs() const { return Quote(test::BinaryPath("sdmvs")); }
  std::string dir_;
};

class DistMpi : public Dist {
 protected:
  void SetUp() override {
    Dist::SetUp();
    if (IsSkipped()) return;
    if (!MpiBuilt()) GTEST_SKIP() << "built without MPI (SDMVS_WITH_MPI=OFF)";
    if (!HaveMpirun()) GTEST_SKIP() << "mpirun not found (apt-get install openmpi-bin)";
  }
  std::string RunCommandFor(const std::string& output, const std::string& extra = "") const {
    const Reference& ref = SharedReference();
    return Sdmvs() + " run " + Quote(ref.scene) + " --output_path " + Quote(output) + " " +
           kRunOptions + " " + extra;
  }
};

TEST(DistUnit, DeviceListGivesEachNodeLocalRankItsEntry) {
  EXPECT_EQ(DeviceSpecForRank("gpu:0,gpu:1", 0), "gpu:0");
  EXPECT_EQ(DeviceSpecForRank("gpu:0,gpu:1", 1), "gpu:1");
  EXPECT_EQ(DeviceSpecForRank("gpu:0,gpu:1", 2), "gpu:0");  // round-robin beyond the list
  EXPECT_EQ(DeviceSpecForRank("gpu:0,gpu:1", 5), "gpu:1");
  EXPECT_EQ(DeviceSpecForRank("cpu", 3), "cpu");
  EXPECT_EQ(DeviceSpecForRank("0:0,,0:1", 1), "0:1");  // empty entries are ignored
  EXPECT_EQ(DeviceSpecForRank("auto", 0), "auto");
  const std::vector<DeviceInfo> devices = ListDevices();
  for (const std::string type : {"cpu", "gpu"}) {
    std::vector<const DeviceInfo*> of_type;
    for (const DeviceInfo& d : devices) {
      if (d.type == type) of_type.push_back(&d);
    }
    for (size_t n = 0; n < of_type.size(); ++n) {
      EXPECT_EQ(SelectDevice(type + ":" + std::to_string(n)).Id(), of_type[n]->Id());
    }
    if (!devices.empty()) {
      const std::string spec = type + ":" + std::to_string(of_type.size());
      try {
        SelectDevice(spec);
        ADD_FAILURE() << spec << " was accepted";
      } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()).find("--device " + spec + ": there is no " + type), 0u)
            << e.what();
      }
    }
  }
}

TEST(DistUnit, LauncherIsDetectedFromTheEnvironment) {
  const char* names[] = {"OMPI_COMM_WORLD_SIZE",
                         "OMPI_COMM_WORLD_RANK",
                         "PMI_SIZE",
                         "PMI_RANK",
                         "PMIX_RANK",
                         "PMIX_SIZE",
                         "SLURM_STEP_NUM_TASKS",
                         "SLURM_PROCID"};
  std::vector<std::pair<std::string, std::string>> saved;
  for (const char* name : names) {
    if (const char* value = std::getenv(name)) saved.emplace_back(name, value);
    unsetenv(name);
  }
  EXPECT_EQ(LaunchedRanks(), 0);
  EXPECT_EQ(LaunchedRank(), 0);
  setenv("SLURM_PROCID", "0", 1);
  setenv("SLURM_STEP_NUM_TASKS", "1", 1);  // a batch script's own shell: not a launch
  EXPECT_EQ(LaunchedRanks(), 0);
  setenv("SLURM_STEP_NUM_TASKS", "8", 1);  // srun -n 8
  setenv("SLURM_PROCID", "5", 1);
  EXPECT_EQ(LaunchedRanks(), 8);
  EXPECT_EQ(LaunchedRank(), 5);
  setenv("OMPI_COMM_WORLD_SIZE", "1", 1);  // mpirun -np 1 counts: the user asked for MPI
  setenv("OMPI_COMM_WORLD_RANK", "0", 1);
  EXPECT_EQ(LaunchedRanks(), 1);
  EXPECT_EQ(LaunchedRank(), 0);
  for (const char* name : names) unsetenv(name);
  for (const auto& [name, value] : saved) setenv(name.c_str(), value.c_str(), 1);
}

TEST(DistUnit, FusionCandidatesSurviveTheirFileAndCorruptionIsNamed) {
  FusionCandidates c;
  c.ref = 4;
  c.width = 3;
  c.height = 2;
  FusionCandidates::Pixel p;
  p.pixel = 5;
  p.depth = 2.5f;
  p.normal = {0, 0.6f, -0.8f};
  p.rgb = {1, 2, 255};
  p.has_rgb = true;
  p.num_sources = 2;
  c.pixels.push_back(p);
  for (uint32_t v : {1u, 7u}) {
    FusionCandidates::Source s;
    s.view = v;
    s.pixel = 100 + v;
    s.depth = 1.0f / 3.0f + v;
    s.normal = {1e-30f, 0, -1};
    s.has_rgb = v == 7;
    s.rgb = {9, 8, static_cast<uint8_t>(v)};
    c.sources.push_back(s);
  }
  const std::string path = test::TempDir() + "/c.bin";
  WriteFusionCandidates(path, c);
  const FusionCandidates back = ReadFusionCandidates(path);
  EXPECT_EQ(back.ref, 4u);
  EXPECT_EQ(back.width, 3);
  EXPECT_EQ(back.height, 2);
  ASSERT_EQ(back.pixels.size(), 1u);
  EXPECT_EQ(back.pixels[0].pixel, 5u);
  EXPECT_EQ(back.pixels[0].depth, 2.5f);  // bit-exact: the merge must recompute the same doubles
  EXPECT_EQ(back.pixels[0].normal, p.normal);
  EXPECT_EQ(back.pixels[0].rgb, p.rgb);
  EXPECT_TRUE(back.pixels[0].has_rgb);
  ASSERT_EQ(back.sources.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.sources[i].view, c.sources[i].view);
    EXPECT_EQ(back.sources[i].pixel, c.sources[i].pixel);
    EXPECT_EQ(back.sources[i].depth, c.sources[i].depth);
    EXPECT_EQ(back.sources[i].normal, c.sources[i].normal);
    EXPECT_EQ(back.sources[i].has_rgb, c.sources[i].has_rgb);
    EXPECT_EQ(back.sources[i].rgb, c.sources[i].rgb);
  }
  // Truncated: the error names the file and a byte offset.
  const std::string bytes = ReadText(path);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() - 10);
  try {
    ReadFusionCandidates(path);
    ADD_FAILURE() << "a truncated file was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find(path + " byte "), 0u) << e.what();
  }
}

TEST_F(Dist, TwoPhaseFusionIsByteIdenticalToOnePassFusion) {
  const Reference& ref = SharedReference();
  const std::unique_ptr<Cluster> single = MakeSingleProcessCluster();
  // min_consistent 1 consumes the most pixels, i.e. stresses the replayed consumption order.
  for (int min_consistent : {1, 2, 3}) {
    SCOPED_TRACE("min_consistent " + std::to_string(min_consistent));
    FusionOptions fo;
    fo.min_consistent = min_consistent;
    WorkspaceOptions one, two;
    one.output_path = dir_ + "/one";
    two.output_path = dir_ + "/two";
    for (const std::string& out : {one.output_path, two.output_path}) {
      fs::create_directories(out);
      fs::copy(ref.plain + "/stereo", out + "/stereo", fs::copy_options::recursive);
    }
    const Workspace ws_one = LoadWorkspace(ref.scene, one);
    const Workspace ws_two = LoadWorkspace(ref.scene, two);
    const FusionReport a = RunFusion(ws_one, fo, true);
    const FusionReport b = RunFusion(ws_two, fo, true, *single);
    ASSERT_GT(a.num_points, 1000u);
    EXPECT_EQ(a.num_points, b.num_points);
    EXPECT_TRUE(ReadText(a.path) == ReadText(b.path)) << "fused.ply differs";
    EXPECT_TRUE(ReadText(a.path + ".vis") == ReadText(b.path + ".vis")) << "fused.ply.vis differs";
    EXPECT_FALSE(fs::exists(two.output_path + "/stereo/fusion")) << "candidates left behind";
    fs::remove_all(one.output_path);
    fs::remove_all(two.output_path);
  }
}

// Without MPI: one round per pass, each round run as two shards, as README describes.
TEST_F(Dist, ViewShardsRunInRoundsGiveTheSameBytes) {
  const Reference& ref = SharedReference();
  const std::string out = dir_ + "/shards";
  for (int pass = 0; pass < kNumPasses; ++pass) {
    for (const char* views : {"0:3", "3:6"}) {
      const Result r = Shell(Sdmvs() + " depth " + Quote(ref.scene) + " --output_path " +
                                 Quote(out) + " " + kDepthOptions + " --quiet --views " + views +
                                 " --PatchMatch.num_geom_passes " + std::to_string(pass),
                             dir_, "round" + std::to_string(pass) + "_" + views[0]);
      ASSERT_EQ(r.code, 0) << r.err;
    }
  }
  const Result fuse =
      Shell(Sdmvs() + " fuse " + Quote(ref.scene) + " --output_path " + Quote(out) + " --quiet",
            dir_, "fuse");
  ASSERT_EQ(fuse.code, 0) << fuse.err;
  EXPECT_EQ(CompareOutputs(ref.plain, out), "");
}

TEST_F(DistMpi, OneTwoAndFourRanksGiveTheSameBytesAsOneProcess) {
  const Reference& ref = SharedReference();
  for (int ranks : {1, 2, 4}) {
    SCOPED_TRACE(std::to_string(ranks) + " ranks");
    const std::string out = dir_ + "/np" + std::to_string(ranks);
    const Result r = Shell(Mpirun(ranks) + RunCommandFor(out), dir_, "np" + std::to_string(ranks));
    ASSERT_EQ(r.code, 0) << r.out << r.err;
    EXPECT_EQ(CompareOutputs(ref.plain, out), "");
    const nlohmann::json report = Report(out);
    ASSERT_EQ(report["ranks"].size(), static_cast<size_t>(ranks));
    EXPECT_EQ(report["depth"]["views_computed"], kNumViews * kNumPasses);
    std::set<int> ranks_used;
    for (const auto& c : report["depth"]["computed"]) ranks_used.insert(c["rank"].get<int>());
    // Dynamic hand-out on shared cores does not promise every rank a view; more than one does.
    if (ranks > 1) EXPECT_GT(ranks_used.size(), 1u) << r.out;
    if (ranks == 4) {
      // The per-view lines name the rank that computed the view.
      EXPECT_NE(r.out.find("  rank "), std::string::npos) << r.out;
    }
  }
}

TEST_F(DistMpi, KilledRankEndsTheJobAndARerunResumesWithTheSameBytes) {
  const Reference& ref = SharedReference();
  const std::string out = dir_ + "/killed";
  const std::string tag = "kill-" + std::to_string(getpid());
  Background job("env SDMVS_TEST_JOB=" + tag + " " + Mpirun(3) + RunCommandFor(out), dir_, "job");
  ASSERT_TRUE(job.started());
  // Kill rank 1 once the first view pass is complete: work is left, and something to resume.
  const Clock::time_point deadline = Clock::now() + std::chrono::seconds(120);
  while (CompletePasses(out).empty() && job.Running() && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(job.Running()) << "the job ended before a rank could be killed:\n" << job.err();
  const pid_t victim = FindRank(tag, 1);
  ASSERT_GT(victim, 0) << "rank 1 not found";
  ASSERT_EQ(kill(victim, SIGKILL), 0);
  const Clock::time_point killed = Clock::now();
  ASSERT_TRUE(job.Wait(60)) << "the job hangs after a rank died";
  const double seconds = std::chrono::duration<double>(Clock::now() - killed).count();
  std::printf("killed rank 1: mpirun exited %d after %.1f s\n", job.code(), seconds);
  EXPECT_NE(job.code(), 0);
  const std::string err = job.err();
  EXPECT_NE(err.find("error: sdmvs rank 0: the job was stopped from outside"), std::string::npos)
      << err;
  EXPECT_NE(err.find("rerun the same command to resume"), std::string::npos) << err;

  // The rerun skips exactly the complete view passes and computes the others.
  const std::set<std::string> complete = CompletePasses(out);
  ASSERT_LT(complete.size(), static_cast<size_t>(kNumViews * kNumPasses)) << "nothing left to do";
  const Result rerun = Shell(Mpirun(2) + RunCommandFor(out), dir_, "rerun");
  ASSERT_EQ(rerun.code, 0) << rerun.out << rerun.err;
  const nlohmann::json report = Report(out);
  std::set<std::string> skipped, computed;
  for (const auto& s : report["depth"]["skipped"]) {
    skipped.insert(s["view"].get<std::string>() + " pass " + std::to_string(s["pass"].get<int>()));
  }
  for (const auto& c : report["depth"]["computed"]) {
    computed.insert(c["view"].get<std::string>() + " pass " + std::to_string(c["pass"].get<int>()));
  }
  std::printf("rerun: %zu view passes skipped, %zu computed\n", skipped.size(), computed.size());
  EXPECT_EQ(skipped, complete);
  EXPECT_EQ(skipped.size() + computed.size(), static_cast<size_t>(kNumViews * kNumPasses));
  for (const std::string& c : computed) EXPECT_EQ(complete.count(c), 0u) << c << " recomputed";
  EXPECT_EQ(CompareOutputs(ref.plain, out), "");
}

TEST_F(DistMpi, SilentRankIsNamedAfterTheTimeout) {
  const std::string out = dir_ + "/stopped";
  const std::string tag = "stop-" + std::to_string(getpid());
  Background job(
      "env SDMVS_TEST_JOB=" + tag + " " + Mpirun(3) + RunCommandFor(out, "--mpi_timeout 3"), dir_,
      "job");
  ASSERT_TRUE(job.started());
  const Clock::time_point deadline = Clock::now() + std::chrono::seconds(120);
  while (CompletePasses(out).empty() && job.Running() && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(job.Running()) << job.err();
  const pid_t victim = FindRank(tag, 1);
  ASSERT_GT(victim, 0);
  ASSERT_EQ(kill(victim, SIGSTOP), 0);  // alive but silent: a hang, not a death
  const bool ended = job.Wait(60);
  if (kill(victim, 0) == 0) {  // mpirun kills it on abort; never leave it behind
    kill(victim, SIGKILL);
    kill(victim, SIGCONT);
  }
  ASSERT_TRUE(ended) << "the job hangs on a silent rank";
  EXPECT_NE(job.code(), 0);
  const std::string err = job.err();
  EXPECT_NE(err.find("error: sdmvs rank 1 sent nothing for "), std::string::npos) << err;
  EXPECT_NE(err.find("(--mpi_timeout 3): it died or hangs"), std::string::npos) << err;
}

TEST_F(DistMpi, FailingViewEndsTheJobWithOneLineNamingViewAndRank) {
  const std::string out = dir_ + "/failing";
  // A folder where view_00's photometric depth map must go: writing it fails on whichever rank
  // gets the view.
  fs::create_directories(out + "/stereo/depth_maps/view_00.png.photometric.bin");
  const Result r = Shell(Mpirun(2) + RunCommandFor(out, "--quiet"), dir_, "failing");
  EXPECT_EQ(r.code, 1) << r.err;
  const size_t at = r.err.find("error: view_00.png (photometric) on rank ");
  ASSERT_NE(at, std::string::npos) << r.err;
  const std::string line = r.err.substr(at, r.err.find('\n', at) - at);
  EXPECT_NE(line.find("cannot write '" + out + "/stereo/depth_maps/view_00.png.photometric.bin'"),
            std::string::npos)
      << line;
  EXPECT_EQ(r.err.find("error:", at + 1), std::string::npos) << "more than one error line:\n"
                                                             << r.err;
  EXPECT_EQ(r.err.find("MPI_ABORT"), std::string::npos) << "the job was aborted:\n" << r.err;
}

}  // namespace
}  // namespace sdmvs
