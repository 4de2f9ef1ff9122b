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
#include "sdmvs/util/atomic_file.h"
#include "support/scene_runs.h"
#include "util/text_parse.h"

namespace {

namespace fs = std::filesystem;
using sdmvs::Error;
using sdmvs::Require;
using sdmvs::bench::ChildRun;
using sdmvs::bench::CommandLine;
using sdmvs::bench::CommandOutput;
using sdmvs::bench::Scene;

std::string Format(const char* format, double a) {
  char text[64];
  std::snprintf(text, sizeof(text), format, a);
  return text;
}

struct Settings {
  std::string data, sdmvs, synth, compare_to, scratch, markdown;
  std::string domains;  // bench_domains binary: its table joins the markdown (empty = none)
  std::string scenes = "temple,walnut";
  std::string runs = "default,acmmp,fast";
  std::vector<std::string> custom;  // NAME:FLAGS
  std::string compare_scenes;       // the scenes --compare_to runs on ("" = all)
  std::string compare_label;        // what the tables call the older binary (default its path)
  std::string device;               // --device of every run ("" = sdmvs's default)
  int max_image_size = 0;           // pixels: cap on every scene (0 = each scene's size)
  bool keep = false;
};

// The flags of a named run; `custom` holds the --custom NAME:FLAGS runs.
std::vector<std::string> RunFlags(const std::string& run, const std::map<std::string, std::string>& custom) {
  const auto it = custom.find(run);
  if (it != custom.end()) return sdmvs::text::Tokenize(it->second);
  if (run == "default") return {};
  if (run == "acmmp") return {"--method", "acmmp"};
  if (run == "sdmvs") return {"--method", "sdmvs"};
  if (run == "fast") return {"--preset", "fast"};
  if (run == "high") return {"--preset", "high"};
  throw Error("--runs: unknown run '" + run + "' (default, acmmp, sdmvs, fast, high, or a --custom name)");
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

// The domain search table from bench_domains's JSON lines: seconds per iteration (both
// colours) of the load-balanced and the serial argmin per kind of domains.
std::string DomainTable(const std::vector<nlohmann::json>& lines) {
  std::map<std::pair<std::string, int>, std::map<std::string, double>> rows;
  for (const nlohmann::json& l : lines) {
    rows[{l["propagation"].get<std::string>(), l["prop_scales"].get<int>()}][l["domain_search"].get<std::string>()] =
        l["seconds_per_iteration"].get<double>();
  }
  std::ostringstream md;
  md << "\n## Domain search\n\n`build/bench_domains --width 640 --height 480 --repeats 10`: the "
        "propagation argmin alone on a random 640x480 cost field, seconds per iteration (both "
        "colours). `--PatchMatch.domain_search auto` takes the faster one on this device kind "
        "(serial on CPUs, balanced elsewhere).\n\n"
     << "| domains | levels | balanced (work-group) | serial | balanced / serial |\n|---|---|---|---|---|\n";
  for (const auto& [key, by_search] : rows) {
    const double balanced = by_search.count("balanced") ? by_search.at("balanced") : 0;
    const double serial = by_search.count("serial") ? by_search.at("serial") : 0;
    md << "| " << key.first << " | " << key.second << " | " << Format("%.3f", balanced) << " | "
       << Format("%.3f", serial) << " | " << (serial > 0 ? Format("%.2f", balanced / serial) : "-") << " |\n";
  }
  return md.str();
}

void WriteMarkdown(const std::string& path, const std::vector<Record>& records, const Settings& s,
                   const std::vector<nlohmann::json>& domain_lines) {
  std::ostringstream md;
  md << "# Measured results\n\n"
     << "Generated by `build/bench_suite --data <shared data> --scenes " << s.scenes << " --runs " << s.runs
     << (s.max_image_size > 0 ? " --max_image_size " + std::to_string(s.max_image_size) : std::string())
     << (s.device.empty() ? std::string() : " --device " + s.device)
     << (s.compare_to.empty() ? "" : " --compare_to <older sdmvs>")
     << (s.compare_scenes.empty() ? std::string() : " --compare_scenes " + s.compare_scenes)
     << (s.domains.empty() ? "" : " --domains build/bench_domains")
     << " --markdown docs/results.md`; "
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
    md << " \"Speed-up\" is the wall time of an older binary ("
       << (s.compare_label.empty() ? s.compare_to : s.compare_label)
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
  if (!domain_lines.empty()) md << DomainTable(domain_lines);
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
  app.add_option("--compare_label", s.compare_label, "what the tables call the older binary, e.g. its commit");
  app.add_option("--compare_scenes", s.compare_scenes, "comma-separated: the scenes --compare_to runs on (default all)");
  app.add_option("--markdown", s.markdown, "write the tables to this file (docs/results.md)");
  app.add_option("--sdmvs", s.sdmvs, "the sdmvs binary measured")->capture_default_str();
  app.add_option("--sdmvs_synth", s.synth, "renders the synthetic scenes")->capture_default_str();
  app.add_option("--scratch", s.scratch, "outputs (default a fresh temporary folder, removed)");
  app.add_flag("--keep", s.keep, "keep the scratch folder");
  app.add_option("--custom", s.custom, "NAME:FLAGS, a run of these sdmvs flags that --runs can name (repeatable)");
  app.add_option("--device", s.device, "sdmvs --device of every run (auto | cpu | gpu | <platform>:<device>)");
  app.add_option("--max_image_size", s.max_image_size, "pixels: cap on every scene's images (0 = each scene's size)");
  app.add_option("--domains", s.domains, "a bench_domains binary: also time the domain search (balanced against serial)");
  CLI11_PARSE(app, argc, argv);
  const bool own_scratch = s.scratch.empty();
  if (own_scratch) s.scratch = (fs::temp_directory_path() / ("sdmvs-suite-" + std::to_string(getpid()))).string();
  fs::create_directories(s.scratch);

  std::map<std::string, std::string> custom;
  for (const std::string& c : s.custom) {
    const size_t colon = c.find(':');
    Require(colon != std::string::npos && colon > 0, "--custom '" + c + "': expected NAME:FLAGS");
    custom[c.substr(0, colon)] = c.substr(colon + 1);
  }
  std::vector<Record> records;
  for (const Scene& scene : sdmvs::bench::MakeScenes(s.scenes, s.data, s.scratch, s.synth, s.max_image_size)) {
    for (const std::string& run : sdmvs::text::SplitList(s.runs)) {
      Record r;
      r.scene = scene.name;
      r.run = run;
      std::vector<std::string> run_flags = RunFlags(run, custom);
      if (!s.device.empty()) {
        run_flags.push_back("--device");
        run_flags.push_back(s.device);
      }
      std::vector<std::string> flags = scene.flags;
      flags.insert(flags.end(), run_flags.begin(), run_flags.end());
      r.command = Command(flags);
      const std::string output = s.scratch + "/" + scene.name + "-" + run;
      r.child = sdmvs::bench::RunScene(s.sdmvs, scene, run_flags, output);
      r.stages = nlohmann::json::parse(sdmvs::bench::ReadText(output + "/sdmvs-report.json"));
      scene.score(output, &r.quality, &r.quality_text);
      const bool compare = !s.compare_to.empty() &&
                           (s.compare_scenes.empty() ||
                            ("," + s.compare_scenes + ",").find("," + scene.name + ",") != std::string::npos);
      if (compare) {
        r.older = sdmvs::bench::RunScene(s.compare_to, scene, run_flags, output + "-older");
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
                             {"quality", r.quality},
                             {"evaluations", r.stages.contains("depth") ? r.stages["depth"].value("evaluations", 0.0) : 0.0}};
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
  std::vector<nlohmann::json> domain_lines;
  if (!s.domains.empty()) {
    const std::string out = CommandOutput(s.domains + " --width 640 --height 480 --repeats 10" +
                                        (s.device.empty() ? std::string() : " --device " + s.device) +
                                        " 2>/dev/null");
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);) {
      if (line.empty() || line[0] != '{') continue;
      const nlohmann::json j = nlohmann::json::parse(line);
      if (j.value("bench", "") != "domains") continue;
      std::cout << line << std::endl;
      domain_lines.push_back(j);
    }
    Require(!domain_lines.empty(), "--domains '" + s.domains + "' printed no domain timing");
    std::fputs(DomainTable(domain_lines).c_str(), stderr);
  }
  if (!s.markdown.empty()) WriteMarkdown(s.markdown, records, s, domain_lines);
  if (own_scratch && !s.keep) {
    std::error_code ignored;
    fs::remove_all(s.scratch, ignored);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return sdmvs::bench::RunMain(Run, argc, argv); }
