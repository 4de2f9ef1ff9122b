// bench_scaling: views per minute of `sdmvs run` for 1, 2, ... MPI ranks on this machine, and a
// time / memory model per view fitted to the 1-rank run that predicts a large job on N devices.
//
//   bench_scaling [--workspace DIR | --views 8 --width 240 --height 180] [--ranks 1,2]
//                 [--iterations 3 --geom_passes 1 --geom_iterations 2] [--device auto]
//                 [--model_views 1000 --model_width 1600 --model_height 1200
//                  --model_sources 10 --model_devices 1,2,4,8,16,32
//                  --model_evaluations_per_second 0]
//
// Without --workspace a synthetic scene is rendered with sdmvs-synth. Each rank count runs
// `mpirun -np R sdmvs run ... --overwrite` (a plain process when MPI is not available and R is
// 1) and reads its sdmvs-report.json. Prints one JSON line per rank count, one for the model,
// then a table. The model:
//   seconds per view pass = evaluations / E + o * pixels, where
//   evaluations = k_pass * pixels * sources * iterations (k_pass fitted per pass kind),
//   E = measured evaluations per second of the device (or --model_evaluations_per_second),
//   o = measured non-PatchMatch seconds per pixel at 1 rank (image decode, map writes, and the
//       rank's one-off program load, which makes it an overestimate for large views);
//   a pass of V views on N devices takes ceil(V / N) view passes (dynamic hand-out, equal
//   views), and passes are sequential (each ends at a barrier).
//   device bytes = PatchMatch::EstimateDeviceBytes scaled by measured / estimated at bench size.
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "sdmvs/dist/cluster.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/patch_match.h"
#include "sdmvs/mvs/depth/patch_match_options.h"
#include "util/text_parse.h"
#include "support/scene_runs.h"

namespace fs = std::filesystem;

namespace {

std::string Quote(const std::string& text) { return "'" + text + "'"; }

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string LoadAverage() {
  std::string text = ReadText("/proc/loadavg");
  return text.substr(0, text.find(' ', text.find(' ', text.find(' ') + 1) + 1));
}

std::vector<int> ParseList(const std::string& text) {
  std::vector<int> values;
  for (const std::string& item : sdmvs::text::SplitList(text)) values.push_back(std::stoi(item));
  return values;
}

uint64_t FolderBytes(const std::string& folder) {
  uint64_t bytes = 0;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(folder, ec);
       it != fs::recursive_directory_iterator(); ++it) {
    if (it->is_regular_file()) bytes += it->file_size();
  }
  return bytes;
}

// CPU seconds (user + system) of every finished child process so far, grandchildren included
// (mpirun waits for its ranks): what a run got of the shared cores.
double ChildrenCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_CHILDREN, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int Run(int argc, char** argv) {
  CLI::App app("bench_scaling: sdmvs views per minute over MPI ranks, and a per-view cost model",
               "bench_scaling");
  std::string workspace, device = "auto", scratch, ranks_text = "1,2",
                         devices_text = "1,2,4,8,16,32";
  int views = 8, width = 240, height = 180, iterations = 3, geom_passes = 1, geom_iterations = 2;
  int model_views = 1000, model_width = 1600, model_height = 1200, model_sources = 10;
  double model_eps = 0;
  bool keep = false;
  app.add_option("--workspace", workspace, "workspace to run on (default: a synthetic scene)");
  app.add_option("--views", views, "synthetic scene: cameras")->capture_default_str();
  app.add_option("--width", width, "synthetic scene: image width, pixels")->capture_default_str();
  app.add_option("--height", height, "synthetic scene: image height, pixels")
      ->capture_default_str();
  app.add_option("--ranks", ranks_text, "comma-separated rank counts")->capture_default_str();
  app.add_option("--iterations", iterations, "photometric iterations")->capture_default_str();
  app.add_option("--geom_passes", geom_passes, "geometric passes")->capture_default_str();
  app.add_option("--geom_iterations", geom_iterations, "iterations per geometric pass")
      ->capture_default_str();
  app.add_option("--device", device, "--device of sdmvs (a list gives one entry per rank)")
      ->capture_default_str();
  app.add_option("--model_views", model_views, "model job: views")->capture_default_str();
  app.add_option("--model_width", model_width, "model job: image width")->capture_default_str();
  app.add_option("--model_height", model_height, "model job: image height")->capture_default_str();
  app.add_option("--model_sources", model_sources, "model job: sources per view")
      ->capture_default_str();
  app.add_option("--model_devices", devices_text, "model job: device counts")
      ->capture_default_str();
  app.add_option("--model_evaluations_per_second", model_eps,
                 "model device throughput; 0 = the device measured here")
      ->capture_default_str();
  app.add_option("--scratch", scratch, "scratch folder (default: a fresh temp folder)");
  app.add_flag("--keep", keep, "keep the scratch folder");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  const fs::path bin = fs::read_symlink("/proc/self/exe").parent_path();
  const std::string sdmvs = (bin / "sdmvs").string(), synth = (bin / "sdmvs-synth").string();
  if (scratch.empty()) {
    scratch = (fs::temp_directory_path() / ("bench_scaling." + std::to_string(getpid()))).string();
  }
  fs::create_directories(scratch);
  if (workspace.empty()) {
    workspace = scratch + "/scene";
    const std::string command = Quote(synth) + " " + Quote(workspace) + " --num_views " +
                                std::to_string(views) + " --width " + std::to_string(width) +
                                " --height " + std::to_string(height) + " --quiet >/dev/null";
    if (std::system(command.c_str()) != 0) throw sdmvs::Error("sdmvs-synth failed: " + command);
  }
  const sdmvs::Workspace ws = sdmvs::LoadWorkspace(workspace, sdmvs::WorkspaceOptions());
  const int num_views = static_cast<int>(ws.model.views.size());
  const bool have_mpi = sdmvs::MpiBuilt() && std::system("command -v mpirun >/dev/null 2>&1") == 0;
  const std::string options = "--clean false --mesh false --overwrite --quiet --device " +
                              Quote(device) + " --PatchMatch.num_iterations " +
                              std::to_string(iterations) + " --PatchMatch.num_geom_passes " +
                              std::to_string(geom_passes) + " --PatchMatch.num_geom_iterations " +
                              std::to_string(geom_iterations) +
                              // The model below extrapolates passes at the working size only.
                              " --PatchMatch.photometric_scale 1";
  // Warm-up: builds the OpenCL programs into the kernel cache, so no timed run pays for it.
  {
    const std::string warm =
        Quote(sdmvs) + " depth " + Quote(workspace) + " --output_path " + Quote(scratch + "/warm") +
        " --views 0:1 --quiet --overwrite " +
        "--PatchMatch.num_iterations 1 --PatchMatch.num_geom_passes 0 >/dev/null";
    if (std::system(warm.c_str()) != 0) throw sdmvs::Error("warm-up run failed: " + warm);
  }

  struct Measured {
    int ranks = 0;
    nlohmann::json report;
    double depth_seconds = 0, fusion_seconds = 0, wall_seconds = 0, cpu_seconds = 0;
    std::string load_before, load_after, launcher;
  };
  std::vector<Measured> runs;
  for (int ranks : ParseList(ranks_text)) {
    Measured m;
    m.ranks = ranks;
    const std::string out = scratch + "/np" + std::to_string(ranks);
    std::string command = Quote(sdmvs) + " run " + Quote(workspace) + " --output_path " +
                          Quote(out) + " " + options + " >" + Quote(out + ".log") + " 2>&1";
    if (have_mpi) {
      m.launcher = "mpirun -np " + std::to_string(ranks);
      command =
          "OMPI_MCA_btl_vader_single_copy_mechanism=none mpirun --allow-run-as-root "
          "--oversubscribe -np " +
          std::to_string(ranks) + " " + command;
    } else if (ranks == 1) {
      m.launcher = "single process (no MPI)";
    } else {
      std::cerr << "bench_scaling: skipping " << ranks << " ranks: MPI not built or no mpirun\n";
      continue;
    }
    m.load_before = LoadAverage();
    const double cpu_before = ChildrenCpuSeconds();
    const auto start = std::chrono::steady_clock::now();
    if (std::system(command.c_str()) != 0) {
      throw sdmvs::Error("run failed (see " + out + ".log): " + command);
    }
    m.wall_seconds = Seconds(start);
    m.cpu_seconds = ChildrenCpuSeconds() - cpu_before;
    m.load_after = LoadAverage();
    m.report = nlohmann::json::parse(ReadText(out + "/sdmvs-report.json"));
    m.depth_seconds = m.report["seconds"]["depth"].get<double>();
    m.fusion_seconds = m.report["seconds"].value("fusion", 0.0);
    double busy = 0;
    for (const auto& c : m.report["depth"]["computed"]) busy += c["seconds"].get<double>();
    const int view_passes = static_cast<int>(m.report["depth"]["computed"].size());
    const nlohmann::json line = {
        {"bench", "scaling"},
        {"ranks", ranks},
        {"launcher", m.launcher},
        {"device", m.report["device"]},
        {"cores", static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN))},
        {"load_average_before", m.load_before},
        {"load_average_after", m.load_after},
        {"views", num_views},
        {"view_passes", view_passes},
        {"width", ws.model.views[0].camera.width},
        {"height", ws.model.views[0].camera.height},
        {"depth_seconds", m.depth_seconds},
        {"fusion_seconds", m.fusion_seconds},
        {"wall_seconds", m.wall_seconds},
        {"cpu_seconds", m.cpu_seconds},
        // The share of the machine's cores this run got; the rest went to other processes.
        {"core_share", m.cpu_seconds / (m.wall_seconds * sysconf(_SC_NPROCESSORS_ONLN))},
        {"views_per_minute", num_views * 60.0 / m.depth_seconds},
        {"view_passes_per_minute", view_passes * 60.0 / m.depth_seconds},
        {"patch_match_busy_fraction", busy / (ranks * m.depth_seconds)}};
    std::cout << line.dump() << std::endl;
    runs.push_back(m);
  }
  if (runs.empty()) throw sdmvs::Error("nothing ran");

  // ---- the model, fitted to the run with the fewest ranks (no idle time in its overhead) ----
  const Measured& base =
      *std::min_element(runs.begin(), runs.end(),
                        [](const Measured& a, const Measured& b) { return a.ranks < b.ranks; });
  std::vector<double> pass_evals(geom_passes + 1, 0), pass_work(geom_passes + 1, 0);
  double total_evals = 0, total_seconds = 0, total_pixels = 0;
  struct Sample {
    double evaluations, seconds;
  };
  std::vector<Sample> samples;
  int max_sources = 0;
  for (const auto& c : base.report["depth"]["computed"]) {
    const int pass = c["pass"].get<int>();
    int view = -1;
    for (int v = 0; v < num_views; ++v) {
      if (ws.model.views[v].name == c["view"].get<std::string>()) view = v;
    }
    const sdmvs::Camera& camera = ws.model.views[view].camera;
    const double pixels = static_cast<double>(camera.width) * camera.height;
    const int sources = static_cast<int>(ws.problems[view].srcs.size());
    max_sources = std::max(max_sources, sources);
    const int iters = pass == 0 ? iterations : geom_iterations;
    pass_evals[pass] += c["evaluations"].get<double>();
    pass_work[pass] += pixels * sources * iters;
    total_evals += c["evaluations"].get<double>();
    total_seconds += c["seconds"].get<double>();
    total_pixels += pixels;
    samples.push_back({c["evaluations"].get<double>(), c["seconds"].get<double>()});
  }
  const double eps_measured = total_evals / total_seconds;
  double max_fit_error = 0;
  for (const Sample& s : samples) {
    max_fit_error =
        std::max(max_fit_error, std::abs(s.evaluations / eps_measured - s.seconds) / s.seconds);
  }
  // Seconds per pixel outside PatchMatch (planning, image decode, map writes) at 1 rank.
  const double overhead_per_pixel =
      std::max(0.0, (base.depth_seconds * base.ranks - total_seconds) / total_pixels);
  sdmvs::PatchMatchOptions pm;
  pm.photometric_scale = "1";  // as the runs above
  pm.num_iterations = iterations;
  pm.num_geom_passes = geom_passes;
  pm.num_geom_iterations = geom_iterations;
  const int bench_width = ws.model.views[0].camera.width,
            bench_height = ws.model.views[0].camera.height;
  const double estimated_bench = static_cast<double>(
      sdmvs::PatchMatch::EstimateDeviceBytes(bench_width, bench_height, max_sources, pm));
  const double measured_bench = base.report["depth"]["peak_device_bytes"].get<double>();
  const double device_scale = measured_bench > 0 ? measured_bench / estimated_bench : 1.0;
  const double model_pixels = static_cast<double>(model_width) * model_height;
  const double eps = model_eps > 0 ? model_eps : eps_measured;
  std::vector<double> model_pass_seconds, per_work;
  for (int pass = 0; pass <= geom_passes; ++pass) {
    const double k = pass_evals[pass] / pass_work[pass];  // evaluations per pixel*source*iteration
    per_work.push_back(k);
    const int iters = pass == 0 ? iterations : geom_iterations;
    model_pass_seconds.push_back(k * model_pixels * model_sources * iters / eps +
                                 overhead_per_pixel * model_pixels);
  }
  const double model_device_bytes =
      device_scale * static_cast<double>(sdmvs::PatchMatch::EstimateDeviceBytes(
                         model_width, model_height, model_sources, pm));
  // Host memory per rank: the bounded caches hold 2 * (1 + sources) images (4 B gray + 3 B RGB
  // per pixel) and as many 5-channel pass maps (20 B per pixel), plus one view's output maps.
  const double model_host_bytes =
      2.0 * (1 + model_sources) * model_pixels * (7 + 20) + 40 * model_pixels;
  // Shared storage: what the bench run wrote per view and pixel, scaled.
  const double storage_per_pixel =
      static_cast<double>(FolderBytes(scratch + "/np" + std::to_string(base.ranks) + "/stereo")) /
      total_pixels * (geom_passes + 1);
  nlohmann::json model = {
      {"bench", "scaling_model"},
      {"fitted_to_ranks", base.ranks},
      {"device", base.report["device"]},
      {"evaluations_per_second_measured", eps_measured},
      {"evaluations_per_second_used", eps},
      {"throughput_source", model_eps > 0 ? "--model_evaluations_per_second" : "measured here"},
      {"max_relative_error_of_fit", max_fit_error},
      {"evaluations_per_pixel_source_iteration", per_work},
      {"overhead_seconds_per_megapixel", overhead_per_pixel * 1e6},
      {"device_bytes_measured_vs_estimated", device_scale},
      {"job",
       {{"views", model_views},
        {"width", model_width},
        {"height", model_height},
        {"sources", model_sources},
        {"iterations", iterations},
        {"geom_passes", geom_passes},
        {"geom_iterations", geom_iterations}}},
      {"seconds_per_view_pass", model_pass_seconds},
      {"device_bytes_per_rank", model_device_bytes},
      {"host_bytes_per_rank", model_host_bytes},
      {"shared_storage_bytes", storage_per_pixel * model_pixels * model_views}};
  nlohmann::json predictions = nlohmann::json::array();
  for (int n : ParseList(devices_text)) {
    double seconds = 0;
    for (double pass_seconds : model_pass_seconds) {
      seconds += std::ceil(static_cast<double>(model_views) / n) * pass_seconds;
    }
    predictions.push_back({{"devices", n},
                           {"depth_hours", seconds / 3600},
                           {"views_per_minute", model_views * 60.0 / seconds},
                           {"device_hours", seconds * n / 3600}});
  }
  model["predictions"] = predictions;
  std::cout << model.dump() << std::endl;

  // ---- table ----
  std::printf("\nmeasured on %s (%ld cores)\n", base.report["device"].get<std::string>().c_str(),
              sysconf(_SC_NPROCESSORS_ONLN));
  std::printf("%-6s %-18s %9s %9s %10s %8s %11s %s\n", "ranks", "launcher", "depth s", "fusion s",
              "views/min", "CPU s", "core share", "load before");
  const long cores = sysconf(_SC_NPROCESSORS_ONLN);
  for (const Measured& m : runs) {
    std::printf("%-6d %-18s %9.1f %9.2f %10.2f %8.1f %11.2f %s\n", m.ranks, m.launcher.c_str(),
                m.depth_seconds, m.fusion_seconds, num_views * 60.0 / m.depth_seconds,
                m.cpu_seconds, m.cpu_seconds / (m.wall_seconds * cores), m.load_before.c_str());
  }
  std::printf(
      "\nmodel: %d views of %dx%d, %d sources, %d+%dx%d iterations; %.3g evaluations/s "
      "(%s); fit error <= %.0f %%\n",
      model_views, model_width, model_height, model_sources, iterations, geom_passes,
      geom_iterations, eps, model_eps > 0 ? "given" : "measured here", 100 * max_fit_error);
  std::printf("per view: %.1f s photometric", model_pass_seconds[0]);
  for (int p = 1; p <= geom_passes; ++p)
    std::printf(", %.1f s geometric %d", model_pass_seconds[p], p);
  std::printf("; %.2f GiB device, %.2f GiB host per rank; %.1f GiB shared storage\n",
              model_device_bytes / (1 << 30), model_host_bytes / (1 << 30),
              storage_per_pixel * model_pixels * model_views / (1 << 30));
  std::printf("%-8s %12s %12s %14s\n", "devices", "depth h", "views/min", "device-hours");
  for (const auto& p : predictions) {
    std::printf("%-8d %12.2f %12.2f %14.2f\n", p["devices"].get<int>(),
                p["depth_hours"].get<double>(), p["views_per_minute"].get<double>(),
                p["device_hours"].get<double>());
  }
  if (!keep) fs::remove_all(scratch);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return sdmvs::bench::RunMain(Run, argc, argv); }
