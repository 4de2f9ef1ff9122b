// bench_suite: what a user's `sdmvs run` costs and gives, on the shared scenes with a reference.
// Every run is the sdmvs binary as a child process (`sdmvs run <scene> [flags]`, from scratch),
// timed by wall clock, its peak resident memory taken from wait4's rusage, its stage times from
// sdmvs-report.json, and its output scored against the scene's reference:
//   temple  points inside the published box + 5 mm (and their share of the cloud)
//   walnut  F1 of fused.ply against reference.ply at 0.5 / 1 / 2 mm (640 px)
//   art, aloe  share of GT pixels (view1, view5) within 1 % / 2 % / one disparity step
//   textured, textureless  share of GT pixels within 1 % (synthetic scenes, rendered here)
// With --compare_to, every run is repeated with that (older) binary right after, and the
// ratio of the two wall times is reported: a speed-up measured back to back on one machine,
// which the machine's load affects alike. --markdown writes the tables as docs/results.md.
//
//   bench_suite --data ../shared/data [--scenes temple,walnut] [--runs default,acmmp,fast]
//               [--compare_to /path/to/older/sdmvs] [--markdown docs/results.md]
//               [--sdmvs build/sdmvs] [--scratch DIR] [--keep]
//
// One JSON line per run on stdout; a table per scene on stderr.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "sdmvs/core/error.h"
#include "sdmvs/eval/cloud_eval.h"
#include "sdmvs/eval/depth_eval.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/util/atomic_file.h"
#include "util/text_parse.h"

namespace {

namespace fs = std::filesystem;
using sdmvs::Error;
using sdmvs::Require;

extern "C" char** environ;

// What one child process took.
struct ChildRun {
  int status = -1;
  double wall_seconds = 0;
  uint64_t peak_rss_bytes = 0;  // ru_maxrss of the child
  double cpu_seconds = 0;       // user + system
};

// Runs `argv` with stdout and stderr into `log`, waits for it.
ChildRun RunChild(const std::vector<std::string>& argv, const std::string& log) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  ChildRun run;
  pid_t pid = 0;
  const auto start = std::chrono::steady_clock::now();
  const int spawned = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  Require(spawned == 0, "cannot start " + argv[0] + ": " + std::strerror(spawned));
  int status = 0;
  struct rusage usage {};
  Require(wait4(pid, &status, 0, &usage) == pid, "waiting for " + argv[0] + " failed");
  run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  run.peak_rss_bytes = static_cast<uint64_t>(usage.ru_maxrss) * 1024;
  run.cpu_seconds = usage.ru_utime.tv_sec + usage.ru_utime.tv_usec * 1e-6 + usage.ru_stime.tv_sec +
                    usage.ru_stime.tv_usec * 1e-6;
  return run;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The first line of a command's output ("" when it fails).
std::string CommandLine(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return "";
  char buffer[512] = {0};
  const char* got = fgets(buffer, sizeof(buffer), pipe);
  pclose(pipe);
  std::string line = got ? buffer : "";
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
  return line;
}

// One scene: where it is, the flags every run on it gets, and how its output is scored.
struct Scene {
  std::string name;
  std::string path;
  std::vector<std::string> flags;
  // Scores the output folder into `quality` (JSON) and a short text for the tables.
  std::function<void(const std::string& output, nlohmann::json* quality, std::string* text)> score;
};

std::string Format(const char* format, double a, double b = 0, double c = 0) {
  char text[128];
  std::snprintf(text, sizeof(text), format, a, b, c);
  return text;
}

// Points of fused.ply inside [min, max].
void ScoreBox(const std::string& output, const Eigen::Vector3f& min, const Eigen::Vector3f& max,
              nlohmann::json* quality, std::string* text) {
  const sdmvs::PointCloud cloud = sdmvs::ReadPly(output + "/fused.ply");
  size_t inside = 0;
  for (const Eigen::Vector3f& p : cloud.points) {
    inside += (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
  }
  const double share = cloud.points.empty() ? 0 : static_cast<double>(inside) / cloud.points.size();
  (*quality)["points"] = cloud.points.size();
  (*quality)["inside_box_5mm"] = inside;
  (*quality)["share_inside"] = share;
  *text = std::to_string(inside) + " inside (" + Format("%.2f", 100 * share) + " %)";
}

void ScoreCloud(const std::string& output, const std::string& reference, nlohmann::json* quality,
                std::string* text) {
  const sdmvs::PointCloud cloud = sdmvs::ReadPly(output + "/fused.ply");
  const sdmvs::PointCloud gt = sdmvs::ReadPly(reference);
  sdmvs::CloudEvalOptions options;
  options.tolerances = {0.0005, 0.001, 0.002};
  const sdmvs::CloudEvalResult r = sdmvs::EvaluateCloud(cloud.points, gt.points, options);
  (*quality)["points"] = cloud.points.size();
  nlohmann::json f1 = nlohmann::json::array();
  for (const sdmvs::ToleranceResult& t : r.per_tolerance) f1.push_back(t.f1);
  (*quality)["f1_0.5_1_2mm"] = f1;
  *text = "F1 " + Format("%.4f / %.4f / %.4f", r.per_tolerance[0].f1, r.per_tolerance[1].f1,
                         r.per_tolerance[2].f1);
}

void ScoreDepth(const std::string& workspace, const std::string& output, nlohmann::json* quality,
                std::string* text) {
  const std::vector<sdmvs::DepthEvalResult> all = sdmvs::EvaluateDepthMaps(workspace, "geometric", output);
  const sdmvs::DepthEvalResult& r = all.back();
  (*quality)["within_1pct"] = r.within_1pct;
  (*quality)["within_2pct"] = r.within_2pct;
  (*quality)["valid_share"] = r.valid_share;
  *text = Format("%.2f / %.2f %%", 100 * r.within_1pct, 100 * r.within_2pct);
  if (r.disparity_scale > 0) {
    (*quality)["within_one_step"] = r.within_one_step;
    (*quality)["median_step_error"] = r.median_step_error;
    *text += Format(", one step %.2f %%", 100 * r.within_one_step);
  }
}

struct Settings {
  std::string data, sdmvs, synth, compare_to, scratch, markdown;
  std::string scenes = "temple,walnut";
  std::string runs = "default,acmmp,fast";
  bool keep = false;
};

std::vector<Scene> MakeScenes(const Settings& s) {
  std::vector<Scene> scenes;
  for (const std::string& name : sdmvs::text::SplitList(s.scenes)) {
    Scene scene;
    scene.name = name;
    if (name == "temple") {
      scene.path = s.data + "/middlebury_templeSparseRing";
      // The published tight box (data README) grown by 5 mm on every side.
      const Eigen::Vector3f margin = Eigen::Vector3f::Constant(0.005f);
      const Eigen::Vector3f min = Eigen::Vector3f(-0.073568f, 0.021728f, -0.012445f) - margin;
      const Eigen::Vector3f max = Eigen::Vector3f(0.028855f, 0.181892f, 0.062736f) + margin;
      scene.score = [min, max](const std::string& out, nlohmann::json* q, std::string* t) {
        ScoreBox(out, min, max, q, t);
      };
    } else if (name == "walnut") {
      scene.path = s.data + "/robovision_walnut_2016_10_24__17_43_17";
      scene.flags = {"--max_image_size", "640"};
      const std::string reference = scene.path + "/reference/reference.ply";
      scene.score = [reference](const std::string& out, nlohmann::json* q, std::string* t) {
        ScoreCloud(out, reference, q, t);
      };
    } else if (name == "art" || name == "aloe") {
      scene.path = s.data + (name == "art" ? "/middlebury2005_Art_halfsize" : "/middlebury2006_Aloe_halfsize");
      // Scored on the depth maps: the cloud's cleanup and mesh add nothing to the score.
      scene.flags = {"--clean", "false", "--mesh", "false"};
      const std::string ws = scene.path;
      scene.score = [ws](const std::string& out, nlohmann::json* q, std::string* t) { ScoreDepth(ws, out, q, t); };
    } else if (name == "textured" || name == "textureless") {
      scene.path = s.scratch + "/scene_" + name;
      std::vector<std::string> synth = {s.synth, scene.path, "--quiet", "--gt_surface_points", "1000"};
      if (name == "textureless") {
        for (const char* a : {"--scene", "textureless", "--weak_texture", "0.04", "--width", "240", "--height", "180"}) {
          synth.push_back(a);
        }
      }
      fs::remove_all(scene.path);
      const ChildRun made = RunChild(synth, s.scratch + "/scene_" + name + ".log");
      Require(made.status == 0, "sdmvs-synth failed for " + name + " (see " + s.scratch + "/scene_" + name + ".log)");
      scene.flags = {"--clean", "false", "--mesh", "false"};
      const std::string ws = scene.path;
      scene.score = [ws](const std::string& out, nlohmann::json* q, std::string* t) { ScoreDepth(ws, out, q, t); };
    } else {
      throw Error("--scenes: unknown scene '" + name + "' (temple, walnut, art, aloe, textured, textureless)");
    }
    Require(fs::is_directory(scene.path), "--data: no " + scene.path);
    scenes.push_back(scene);
  }
  return scenes;
}

// The flags of a named run.
std::vector<std::string> RunFlags(const std::string& run) {
  if (run == "default") return {};
  if (run == "acmmp") return {"--method", "acmmp"};
  if (run == "sdmvs") return {"--method", "sdmvs"};
  if (run == "fast") return {"--preset", "fast"};
  if (run == "high") return {"--preset", "high"};
  throw Error("--runs: unknown run '" + run + "' (default, acmmp, sdmvs, fast, high)");
}

std::string Command(const std::vector<std::string>& flags) {
  std::string text = "sdmvs run <scene>";
  for (const std::string& f : flags) text += " " + f;
  return text;
}

struct Record {
  std::string scene, run, command;
  ChildRun child, older;
  bool compared = false;
  nlohmann::json stages, quality;
  std::string quality_text;
};

double Stage(const nlohmann::json& report, const char* name) {
  return report.contains("seconds") && report["seconds"].contains(name) ? report["seconds"][name].get<double>() : 0;
}

void WriteMarkdown(const std::string& path, const std::vector<Record>& records, const Settings& s) {
  std::ostringstream md;
  md << "# Measured results\n\n"
     << "Generated by `build/bench_suite --data <shared data> --scenes " << s.scenes << " --runs " << s.runs
     << (s.compare_to.empty() ? "" : " --compare_to <older sdmvs>") << " --markdown docs/results.md`; "
     << "do not edit by hand.\n\n";
  const std::string cpu = CommandLine("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'");
  const std::string commit = CommandLine(std::string("git -C ") + SDMVS_SOURCE_DIR + " rev-parse --short HEAD 2>/dev/null");
  std::string device;
  if (!records.empty() && records.front().stages.contains("device")) device = records.front().stages["device"];
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%Y-%m-%d", std::gmtime(&now));
  md << "Machine: " << cpu << ", " << sysconf(_SC_NPROCESSORS_ONLN) << " cores; device " << device
     << "; commit " << commit << "; " << date << ".\n\n"
     << "Each row is one `sdmvs run` from scratch as a child process: wall time, the stages from its "
        "`sdmvs-report.json` (seconds), peak resident memory (rusage), and its output scored against "
        "the scene's reference.";
  if (!s.compare_to.empty()) {
    md << " \"Speed-up\" is the wall time of an older binary (" << s.compare_to
       << ") on the same run, right after, divided by this one's.";
  }
  md << "\n";
  std::string scene;
  for (const Record& r : records) {
    if (r.scene != scene) {
      scene = r.scene;
      md << "\n## " << scene << "\n\n| run | wall s | depth | fusion | clean | mesh | peak MiB | quality |"
         << (s.compare_to.empty() ? "" : " speed-up |") << "\n|---|---|---|---|---|---|---|---|"
         << (s.compare_to.empty() ? "" : "---|") << "\n";
    }
    md << "| `" << r.command << "` | " << Format("%.1f", r.child.wall_seconds) << " | "
       << Format("%.1f", Stage(r.stages, "depth")) << " | " << Format("%.1f", Stage(r.stages, "fusion")) << " | "
       << Format("%.1f", Stage(r.stages, "clean")) << " | " << Format("%.1f", Stage(r.stages, "mesh")) << " | "
       << Format("%.0f", r.child.peak_rss_bytes / 1048576.0) << " | " << r.quality_text << " |";
    if (!s.compare_to.empty()) {
      md << " " << (r.compared ? Format("%.2fx", r.older.wall_seconds / r.child.wall_seconds) : "-") << " |";
    }
    md << "\n";
  }
  const std::string text = md.str();
  sdmvs::WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

int Run(int argc, char** argv) {
  CLI::App app("bench_suite: `sdmvs run` on the shared scenes: time, memory, quality", "bench_suite");
  Settings s;
  const fs::path here = fs::path(argv[0]).parent_path();
  s.sdmvs = (here / "sdmvs").string();
  s.synth = (here / "sdmvs-synth").string();
  app.add_option("--data", s.data, "the shared data folder (middlebury_templeSparseRing, ...)")->required();
  app.add_option("--scenes", s.scenes, "temple, walnut, art, aloe, textured, textureless")->capture_default_str();
  app.add_option("--runs", s.runs, "default, acmmp, sdmvs, fast, high")->capture_default_str();
  app.add_option("--compare_to", s.compare_to, "an older sdmvs binary, run right after each run");
  app.add_option("--markdown", s.markdown, "write the tables to this file (docs/results.md)");
  app.add_option("--sdmvs", s.sdmvs, "the sdmvs binary measured")->capture_default_str();
  app.add_option("--sdmvs_synth", s.synth, "renders the synthetic scenes")->capture_default_str();
  app.add_option("--scratch", s.scratch, "outputs (default a fresh temporary folder, removed)");
  app.add_flag("--keep", s.keep, "keep the scratch folder");
  CLI11_PARSE(app, argc, argv);
  const bool own_scratch = s.scratch.empty();
  if (own_scratch) s.scratch = (fs::temp_directory_path() / ("sdmvs-suite-" + std::to_string(getpid()))).string();
  fs::create_directories(s.scratch);

  std::vector<Record> records;
  for (const Scene& scene : MakeScenes(s)) {
    for (const std::string& run : sdmvs::text::SplitList(s.runs)) {
      Record r;
      r.scene = scene.name;
      r.run = run;
      std::vector<std::string> flags = scene.flags;
      for (const std::string& f : RunFlags(run)) flags.push_back(f);
      r.command = Command(flags);
      auto launch = [&](const std::string& binary, const std::string& tag, ChildRun* out) {
        const std::string output = s.scratch + "/" + scene.name + "-" + run + "-" + tag;
        fs::remove_all(output);
        std::vector<std::string> argv = {binary, "run", scene.path, "--output_path", output, "--quiet"};
        argv.insert(argv.end(), flags.begin(), flags.end());
        *out = RunChild(argv, output + ".log");
        Require(out->status == 0, binary + " " + r.command + " failed with status " + std::to_string(out->status) +
                                      ": " + Slurp(output + ".log"));
        return output;
      };
      const std::string output = launch(s.sdmvs, "new", &r.child);
      r.stages = nlohmann::json::parse(Slurp(output + "/sdmvs-report.json"));
      scene.score(output, &r.quality, &r.quality_text);
      if (!s.compare_to.empty()) {
        launch(s.compare_to, "older", &r.older);
        r.compared = true;
      }
      nlohmann::json line = {{"bench", "suite"},
                             {"scene", r.scene},
                             {"run", r.run},
                             {"command", r.command},
                             {"wall_seconds", r.child.wall_seconds},
                             {"cpu_seconds", r.child.cpu_seconds},
                             {"peak_rss_bytes", r.child.peak_rss_bytes},
                             {"seconds", r.stages.value("seconds", nlohmann::json::object())},
                             {"quality", r.quality}};
      if (r.compared) {
        line["older_wall_seconds"] = r.older.wall_seconds;
        line["older_peak_rss_bytes"] = r.older.peak_rss_bytes;
        line["speedup"] = r.older.wall_seconds / r.child.wall_seconds;
      }
      std::cout << line.dump() << std::endl;
      std::fprintf(stderr, "%-12s %-8s wall %7.1f s  rss %6.0f MiB  %s", r.scene.c_str(), r.run.c_str(),
                   r.child.wall_seconds, r.child.peak_rss_bytes / 1048576.0, r.quality_text.c_str());
      if (r.compared) {
        std::fprintf(stderr, "  (older: %.1f s, %.0f MiB, speed-up %.2fx)", r.older.wall_seconds,
                     r.older.peak_rss_bytes / 1048576.0, r.older.wall_seconds / r.child.wall_seconds);
      }
      std::fprintf(stderr, "\n");
      records.push_back(r);
    }
  }
  if (!s.markdown.empty()) WriteMarkdown(s.markdown, records, s);
  if (own_scratch && !s.keep) {
    std::error_code ignored;
    fs::remove_all(s.scratch, ignored);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
