#include "support/scene_runs.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/eval/cloud_eval.h"
#include "sdmvs/eval/depth_eval.h"
#include "sdmvs/io/ply.h"
#include "util/text_parse.h"

extern "C" char** environ;

namespace sdmvs::bench {
namespace {

namespace fs = std::filesystem;

std::string Format(const char* format, double a, double b = 0, double c = 0) {
  char text[128];
  std::snprintf(text, sizeof(text), format, a, b, c);
  return text;
}

// Points of fused.ply inside [min, max].
void ScoreBox(const std::string& output, const Eigen::Vector3f& min, const Eigen::Vector3f& max,
              nlohmann::json* quality, std::string* text) {
  const PointCloud cloud = ReadPly(output + "/fused.ply");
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
  const PointCloud cloud = ReadPly(output + "/fused.ply");
  const PointCloud gt = ReadPly(reference);
  CloudEvalOptions options;
  options.tolerances = {0.0005, 0.001, 0.002};
  const CloudEvalResult r = EvaluateCloud(cloud.points, gt.points, options);
  (*quality)["points"] = cloud.points.size();
  nlohmann::json f1 = nlohmann::json::array();
  for (const ToleranceResult& t : r.per_tolerance) f1.push_back(t.f1);
  (*quality)["f1_0.5_1_2mm"] = f1;
  *text = "F1 " + Format("%.4f / %.4f / %.4f", r.per_tolerance[0].f1, r.per_tolerance[1].f1,
                         r.per_tolerance[2].f1);
}

void ScoreDepth(const std::string& workspace, const std::string& output, nlohmann::json* quality,
                std::string* text) {
  const std::vector<DepthEvalResult> all = EvaluateDepthMaps(workspace, "geometric", output);
  const DepthEvalResult& r = all.back();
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

}  // namespace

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

int RunMain(int (*run)(int, char**), int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string CommandOutput(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return "";
  std::string out;
  char buffer[4096];
  for (size_t got; (got = fread(buffer, 1, sizeof(buffer), pipe)) > 0;) out.append(buffer, got);
  pclose(pipe);
  return out;
}

std::string CommandLine(const std::string& command) {
  std::string line = CommandOutput(command);
  line = line.substr(0, line.find('\n'));
  while (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

std::vector<Scene> MakeScenes(const std::string& names, const std::string& data,
                              const std::string& scratch, const std::string& synth_binary,
                              int max_image_size) {
  std::vector<Scene> scenes;
  for (const std::string& name : text::SplitList(names)) {
    Scene scene;
    scene.name = name;
    if (name == "temple") {
      scene.path = data + "/middlebury_templeSparseRing";
      // The published tight box (data README) grown by 5 mm on every side.
      const Eigen::Vector3f margin = Eigen::Vector3f::Constant(0.005f);
      const Eigen::Vector3f min = Eigen::Vector3f(-0.073568f, 0.021728f, -0.012445f) - margin;
      const Eigen::Vector3f max = Eigen::Vector3f(0.028855f, 0.181892f, 0.062736f) + margin;
      scene.score = [min, max](const std::string& out, nlohmann::json* q, std::string* t) {
        ScoreBox(out, min, max, q, t);
      };
    } else if (name == "walnut") {
      scene.path = data + "/robovision_walnut_2016_10_24__17_43_17";
      scene.flags = {"--max_image_size", "640"};
      const std::string reference = scene.path + "/reference/reference.ply";
      scene.score = [reference](const std::string& out, nlohmann::json* q, std::string* t) {
        ScoreCloud(out, reference, q, t);
      };
    } else if (name == "art" || name == "aloe") {
      scene.path = data + (name == "art" ? "/middlebury2005_Art_halfsize" : "/middlebury2006_Aloe_halfsize");
      // Scored on the depth maps: the cloud's cleanup and mesh add nothing to the score.
      scene.flags = {"--clean", "false", "--mesh", "false"};
      const std::string ws = scene.path;
      scene.score = [ws](const std::string& out, nlohmann::json* q, std::string* t) { ScoreDepth(ws, out, q, t); };
    } else if (name == "textured" || name == "textureless") {
      scene.path = scratch + "/scene_" + name;
      std::vector<std::string> synth = {synth_binary, scene.path, "--quiet", "--gt_surface_points", "1000"};
      if (name == "textureless") {
        for (const char* a : {"--scene", "textureless", "--weak_texture", "0.04", "--width", "240", "--height", "180"}) {
          synth.push_back(a);
        }
      }
      fs::remove_all(scene.path);
      const ChildRun made = RunChild(synth, scratch + "/scene_" + name + ".log");
      Require(made.status == 0, "sdmvs-synth failed for " + name + " (see " + scratch + "/scene_" + name + ".log)");
      scene.flags = {"--clean", "false", "--mesh", "false"};
      const std::string ws = scene.path;
      scene.score = [ws](const std::string& out, nlohmann::json* q, std::string* t) { ScoreDepth(ws, out, q, t); };
    } else {
      throw Error("--scenes: unknown scene '" + name + "' (temple, walnut, art, aloe, textured, textureless)");
    }
    Require(fs::is_directory(scene.path), "--data: no " + scene.path);
    if (max_image_size > 0) {
      bool capped = false;
      for (size_t i = 0; i + 1 < scene.flags.size(); ++i) {
        if (scene.flags[i] == "--max_image_size") {
          scene.flags[i + 1] = std::to_string(std::min(max_image_size, std::stoi(scene.flags[i + 1])));
          capped = true;
        }
      }
      if (!capped) {
        scene.flags.push_back("--max_image_size");
        scene.flags.push_back(std::to_string(max_image_size));
      }
    }
    scenes.push_back(scene);
  }
  return scenes;
}

ChildRun RunScene(const std::string& binary, const Scene& scene, const std::vector<std::string>& flags,
                  const std::string& output) {
  fs::remove_all(output);
  std::vector<std::string> argv = {binary, "run", scene.path, "--output_path", output, "--quiet"};
  argv.insert(argv.end(), scene.flags.begin(), scene.flags.end());
  argv.insert(argv.end(), flags.begin(), flags.end());
  const ChildRun run = RunChild(argv, output + ".log");
  std::string command;
  for (const std::string& a : argv) command += " " + a;
  Require(run.status == 0, "failed with status " + std::to_string(run.status) + ":" + command + "\n" +
                               ReadText(output + ".log"));
  return run;
}

}  // namespace bench
