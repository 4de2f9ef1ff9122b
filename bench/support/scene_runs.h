// Shared by the benchmarks that run the sdmvs binary on the shared scenes (bench_suite,
// ablation): child processes timed with their peak memory, and the scenes with their
// references and scores.
#pragma once
#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace sdmvs::bench {

// What one child process took.
struct ChildRun {
  int status = -1;
  double wall_seconds = 0;
  uint64_t peak_rss_bytes = 0;  // ru_maxrss of the child
  double cpu_seconds = 0;       // user + system
};

// Runs `argv` (argv[0] a path) with stdout and stderr into the file `log`, waits for it.
ChildRun RunChild(const std::vector<std::string>& argv, const std::string& log);

std::string ReadText(const std::string& path);

// A benchmark's main: runs `run`, prints an exception as one "error: ..." line and returns 1.
int RunMain(int (*run)(int, char**), int argc, char** argv);
// Everything a shell command prints on stdout ("" when it cannot be started).
std::string CommandOutput(const std::string& command);
// The first line a shell command prints ("" when it fails).
std::string CommandLine(const std::string& command);

// One scene: where it is, the flags every run on it gets, and how its output is scored.
struct Scene {
  std::string name;
  std::string path;
  std::vector<std::string> flags;
  // Scores an output folder of `sdmvs run` on the scene into `quality` and a short text.
  std::function<void(const std::string& output, nlohmann::json* quality, std::string* text)> score;
};

// The scenes named in `names` (comma-separated: temple, walnut, art, aloe, textured,
// textureless) under `data`; the synthetic ones are rendered into `scratch` with `synth`
// (sdmvs-synth). `max_image_size` > 0 caps every scene's images (the walnut's own cap is 640).
std::vector<Scene> MakeScenes(const std::string& names, const std::string& data,
                              const std::string& scratch, const std::string& synth,
                              int max_image_size = 0);

// Runs `binary run <scene> --output_path <output> --quiet <scene flags> <flags>` from scratch;
// throws Error with the log when it fails.
ChildRun RunScene(const std::string& binary, const Scene& scene, const std::vector<std::string>& flags,
                  const std::string& output);

}  // namespace sdmvs::bench
