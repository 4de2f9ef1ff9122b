// ablation: the paper's Table 3 on every shared scene with a reference. Each row is the full
// method (`sdmvs run --method sdmvs`) with one part swapped for its baseline; every row runs on
// every scene from scratch (the sdmvs binary as a child process, seed 0) and is scored as
// bench_suite scores it (temple: points inside its box; walnut: F1 at 0.5 / 1 / 2 mm; Art,
// Aloe: GT pixels within 1 % / 2 % / one disparity step; synthetic scenes: within 1 %), with
// its wall time.
//
//   ablation --data ../shared/data [--scenes art,aloe,textured,textureless,walnut,temple]
//            [--rows full,no_adp_cost,...] [--max_image_size N] [--markdown docs/ablation.md]
//            [--sdmvs build/sdmvs] [--scratch DIR] [--keep]
//
// One JSON line per (row, scene) on stdout, the table on stderr and in --markdown.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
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
using sdmvs::Require;

struct Row {
  std::string key, label;
  std::vector<std::string> flags;  // after --method sdmvs
  std::string note;
};

const std::vector<Row>& Rows() {
  static const std::vector<Row> rows = {
      {"full", "SD-MVS (full)", {}, ""},
      {"no_adp_cost", "w/o Adp. Cost", {"--PatchMatch.cost_patch", "square"}, "square matching window"},
      {"no_mul_cost", "w/o Mul. Cost", {"--PatchMatch.cost_scales", "1"},
       "the full method's cost is at one level already: this row is the full method"},
      {"mul_cost", "w/ Mul. Cost (3 levels)", {"--PatchMatch.cost_scales", "3"},
       "the paper's multi-scale cost, which the full method leaves out"},
      {"acm_cost", "w/ ACM. Cost",
       {"--PatchMatch.cost_patch", "square", "--PatchMatch.cost_scales", "1", "--PatchMatch.weight_pc", "0"},
       "square window, one level, no C_pc"},
      {"no_adp_pro", "w/o Adp. Pro.", {"--PatchMatch.propagation", "acmmp"}, "ACMMP's domains, over 3 levels"},
      {"no_mul_pro", "w/o Mul. Pro.", {"--PatchMatch.prop_scales", "1"}, "deformed domains at level 0 only"},
      {"acm_pro", "w/ ACM. Pro.", {"--PatchMatch.propagation", "acmmp", "--PatchMatch.prop_scales", "1"},
       "ACMMP's propagation"},
      {"no_sph_ref", "w/o Sph. Ref.", {"--PatchMatch.refine", "acmmp"}, "ACMMP's refinement"},
      {"no_em_a", "w/o EM (1, .5, .5)",
       {"--PatchMatch.em", "off", "--PatchMatch.weight_rp", "0.5", "--PatchMatch.weight_pc", "0.5"},
       "fixed weights (1, 0.5, 0.5)"},
      {"no_em_b", "w/o EM (1, .2, .2)", {"--PatchMatch.em", "off"}, "fixed weights (1, 0.2, 0.2)"},
      {"geom_same", "all parts in every pass", {"--PatchMatch.geom_parts", "same"},
       "the masks, the coarse levels and the spherical refinement in the geometric passes too (the paper)"},
      {"baseline", "ACMMP baseline (`--method acmmp`)", {"--method", "acmmp"}, "every switch at the baseline's value"},
  };
  return rows;
}

// The one figure per scene the table shows.
std::string Headline(const std::string& scene, const nlohmann::json& q) {
  char text[96];
  if (scene == "temple") {
    std::snprintf(text, sizeof(text), "%lld (%.2f %%)", q["inside_box_5mm"].get<long long>(),
                  100 * q["share_inside"].get<double>());
  } else if (scene == "walnut") {
    const auto& f1 = q["f1_0.5_1_2mm"];
    std::snprintf(text, sizeof(text), "%.4f / %.4f / %.4f", f1[0].get<double>(), f1[1].get<double>(),
                  f1[2].get<double>());
  } else if (q.contains("within_one_step")) {
    std::snprintf(text, sizeof(text), "%.2f / %.2f %%", 100 * q["within_1pct"].get<double>(),
                  100 * q["within_one_step"].get<double>());
  } else {
    std::snprintf(text, sizeof(text), "%.2f %%", 100 * q["within_1pct"].get<double>());
  }
  return text;
}

std::string SceneHeading(const std::string& scene) {
  if (scene == "temple") return "temple: inside box + 5 mm";
  if (scene == "walnut") return "walnut: F1 .5 / 1 / 2 mm";
  if (scene == "art" || scene == "aloe") return scene + ": within 1 % / one step";
  return scene + ": within 1 %";
}

int Run(int argc, char** argv) {
  CLI::App app("ablation: the paper's Table 3 rows on every shared scene with a reference", "ablation");
  const fs::path here = fs::path(argv[0]).parent_path();
  std::string data, scenes_text = "art,aloe,textured,textureless,walnut,temple", rows_text, markdown, scratch;
  std::string sdmvs = (here / "sdmvs").string(), synth = (here / "sdmvs-synth").string();
  int max_image_size = 0;
  bool keep = false;
  app.add_option("--data", data, "the shared data folder")->required();
  app.add_option("--scenes", scenes_text, "art, aloe, textured, textureless, walnut, temple")->capture_default_str();
  app.add_option("--rows", rows_text, "comma-separated row keys (default all)");
  app.add_option("--max_image_size", max_image_size, "pixels: cap on every scene's images (0 = each scene's size)")
      ->capture_default_str();
  app.add_option("--markdown", markdown, "write the table to this file (docs/ablation.md)");
  app.add_option("--sdmvs", sdmvs, "the sdmvs binary")->capture_default_str();
  app.add_option("--sdmvs_synth", synth, "renders the synthetic scenes")->capture_default_str();
  app.add_option("--scratch", scratch, "outputs (default a fresh temporary folder, removed)");
  app.add_flag("--keep", keep, "keep the scratch folder");
  CLI11_PARSE(app, argc, argv);
  const bool own_scratch = scratch.empty();
  if (own_scratch) scratch = (fs::temp_directory_path() / ("sdmvs-ablation-" + std::to_string(getpid()))).string();
  fs::create_directories(scratch);
  const std::vector<sdmvs::bench::Scene> scenes =
      sdmvs::bench::MakeScenes(scenes_text, data, scratch, synth, max_image_size);
  std::vector<Row> rows;
  for (const Row& row : Rows()) {
    if (rows_text.empty() || ("," + rows_text + ",").find("," + row.key + ",") != std::string::npos) rows.push_back(row);
  }
  Require(!rows.empty(), "--rows '" + rows_text + "': no such row");

  // results[row][scene] = (headline, seconds)
  std::map<std::string, std::map<std::string, std::pair<std::string, double>>> results;
  for (const Row& row : rows) {
    for (const sdmvs::bench::Scene& scene : scenes) {
      // Every score is of fused.ply or of the depth maps: cleanup and meshing are not run.
      // A row that names its own method (the baseline) runs that one instead of the full method.
      const bool own_method = std::find(row.flags.begin(), row.flags.end(), "--method") != row.flags.end();
      std::vector<std::string> flags;
      if (!own_method) flags = {"--method", "sdmvs"};
      if (std::find(scene.flags.begin(), scene.flags.end(), "--mesh") == scene.flags.end()) {
        flags.insert(flags.begin(), {"--clean", "false", "--mesh", "false"});
      }
      flags.insert(flags.end(), row.flags.begin(), row.flags.end());
      const std::string output = scratch + "/" + row.key + "-" + scene.name;
      const sdmvs::bench::ChildRun run = sdmvs::bench::RunScene(sdmvs, scene, flags, output);
      nlohmann::json quality;
      std::string text;
      scene.score(output, &quality, &text);
      results[row.key][scene.name] = {Headline(scene.name, quality), run.wall_seconds};
      nlohmann::json line = {{"bench", "ablation"}, {"row", row.key}, {"label", row.label},
                             {"scene", scene.name}, {"flags", flags}, {"wall_seconds", run.wall_seconds},
                             {"quality", quality}};
      std::cout << line.dump() << std::endl;
      std::fprintf(stderr, "%-12s %-12s %8.1f s  %s\n", row.key.c_str(), scene.name.c_str(), run.wall_seconds,
                   text.c_str());
    }
  }

  std::ostringstream md;
  md << "# Ablation (the paper's Table 3 on the shared scenes)\n\n"
     << "Generated by `build/ablation --data <shared data> --scenes " << scenes_text
     << (max_image_size > 0 ? " --max_image_size " + std::to_string(max_image_size) : std::string())
     << " --markdown docs/ablation.md`; do not edit by hand.\n\n";
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%Y-%m-%d", std::gmtime(&now));
  md << "Machine: "
     << sdmvs::bench::CommandLine("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'") << ", "
     << sysconf(_SC_NPROCESSORS_ONLN) << " cores; commit "
     << sdmvs::bench::CommandLine(std::string("git -C ") + SDMVS_SOURCE_DIR + " rev-parse --short HEAD 2>/dev/null")
     << "; " << date << ".\n\n"
     << "Each row is `sdmvs run --method sdmvs --clean false --mesh false` with the row's flags, from "
        "scratch, seed 0"
     << (max_image_size > 0 ? ", images capped at " + std::to_string(max_image_size) + " pixels" : std::string())
     << "; each cell the scene's score and the run's wall time in seconds.\n\n| row | flags |";
  for (const auto& scene : scenes) md << " " << SceneHeading(scene.name) << " |";
  md << " total s |\n|---|---|";
  for (size_t i = 0; i < scenes.size(); ++i) md << "---|";
  md << "---|\n";
  for (const Row& row : rows) {
    std::string flags;
    for (const std::string& f : row.flags) flags += (flags.empty() ? "" : " ") + f;
    md << "| " << row.label << " | " << (flags.empty() ? "" : "`" + flags + "`") << " |";
    double total = 0;
    for (const auto& scene : scenes) {
      const auto& [headline, seconds] = results[row.key][scene.name];
      char cell[160];
      std::snprintf(cell, sizeof(cell), " %s, %.0f s |", headline.c_str(), seconds);
      md << cell;
      total += seconds;
    }
    char cell[32];
    std::snprintf(cell, sizeof(cell), " %.0f |", total);
    md << cell << "\n";
  }
  md << "\nRows:\n\n";
  for (const Row& row : rows) {
    if (!row.note.empty()) md << "- " << row.label << ": " << row.note << ".\n";
  }
  const std::string table = md.str();
  std::cerr << "\n" << table;
  if (!markdown.empty()) sdmvs::WriteFileAtomically(markdown, [&](std::ostream& out) { out << table; });
  if (own_scratch && !keep) {
    std::error_code ignored;
    fs::remove_all(scratch, ignored);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return sdmvs::bench::RunMain(Run, argc, argv); }
