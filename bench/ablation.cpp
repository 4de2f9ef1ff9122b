// ablation: the paper's Table 3 rows on one scene. Each row is the full method with one part
// swapped for its baseline; every row runs depth + fusion from scratch (same seed) and is scored
// against a GT cloud or mesh (accuracy / completeness / F1 at two tolerances) and, where the
// workspace has gt/<image>.depth.bin maps, by the share of pixels within 1 % depth.
//
//   ablation <workspace> --gt <gt.ply> --tolerances 0.02,0.05 [--max_image_size N]
//            [--rows full,acm_cost,...] [--scratch DIR] [--device auto]
//            [--bbox xmin,ymin,zmin,xmax,ymax,zmax]   (region of interest, as `sdmvs run --bbox`)
//
// Prints one JSON line per row and a table at the end.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <functional>
#include <iostream>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/eval/cloud_eval.h"
#include "sdmvs/eval/depth_eval.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/depth/full_method.h"
#include "sdmvs/mvs/fusion/fusion.h"
#include "util/text_parse.h"

namespace fs = std::filesystem;
using namespace sdmvs;

namespace {

struct Row {
  std::string key, label;
  std::function<void(PatchMatchOptions*)> change;
};

const std::vector<Row>& Rows() {
  static const std::vector<Row> rows = {
      {"acm_cost", "w/ ACM. Cost", [](PatchMatchOptions* o) { o->cost_patch = "square"; o->cost_scales = 1; o->weight_pc = 0; }},
      {"no_adp_cost", "w/o Adp. Cost", [](PatchMatchOptions* o) { o->cost_patch = "square"; }},
      {"no_mul_cost", "w/o Mul. Cost", [](PatchMatchOptions* o) { o->cost_scales = 1; }},
      {"acm_pro", "w/ ACM. Pro.", [](PatchMatchOptions* o) { o->propagation = "acmmp"; o->prop_scales = 1; }},
      {"no_adp_pro", "w/o Adp. Pro.", [](PatchMatchOptions* o) { o->propagation = "acmmp"; }},
      {"no_mul_pro", "w/o Mul. Pro.", [](PatchMatchOptions* o) { o->prop_scales = 1; }},
      {"no_ref", "w/o Ref.", [](PatchMatchOptions* o) { o->refine = "none"; }},
      {"gip_ref", "w/ Gip. Ref.", [](PatchMatchOptions* o) { o->refine = "gipuma"; }},
      {"acm_ref", "w/ ACM. Ref.", [](PatchMatchOptions* o) { o->refine = "acmmp"; }},
      {"no_em_055", "w/o EM (1,0.5,0.5)", [](PatchMatchOptions* o) { o->em = "off"; o->weight_rp = 0.5f; o->weight_pc = 0.5f; }},
      {"no_em_022", "w/o EM (1,0.2,0.2)", [](PatchMatchOptions* o) { o->em = "off"; }},
      {"full", "full", [](PatchMatchOptions*) {}},
      // Not a Table 3 row: the masks and the coarse levels in the geometric passes too.
      {"geom_same", "all parts in every pass", [](PatchMatchOptions* o) { o->geom_parts = "same"; }},
      // Not a Table 3 row: every switch at its ACMMP setting, the reference the issues compare to.
      {"baseline", "ACMMP baseline", [](PatchMatchOptions* o) { *o = PatchMatchOptions(); }},
  };
  return rows;
}

std::vector<double> ParseList(const std::string& text) {
  std::vector<double> v;
  for (const std::string& item : text::SplitList(text, /*keep_empty=*/true)) v.push_back(std::stod(item));
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ablation: the paper's Table 3 rows on one scene"};
  std::string workspace, gt_path, tolerances = "0.02,0.05", rows_text, scratch, device = "auto", bbox;
  int max_image_size = 0;
  app.add_option("workspace", workspace, "workspace folder")->required();
  app.add_option("--gt", gt_path, "GT point cloud or mesh (PLY)")->required();
  app.add_option("--tolerances", tolerances, "two tolerances, scene units");
  app.add_option("--max_image_size", max_image_size, "pixels; 0 = full resolution");
  app.add_option("--rows", rows_text, "comma-separated row keys (default: all)");
  app.add_option("--scratch", scratch, "folder for the rows' outputs (default: temp)");
  app.add_option("--device", device, "auto | cpu | gpu | <platform>:<device>");
  app.add_option("--bbox", bbox, "region of interest xmin,ymin,zmin,xmax,ymax,zmax (depth range + fusion crop)");
  CLI11_PARSE(app, argc, argv);
  try {
    if (scratch.empty()) scratch = (fs::temp_directory_path() / "sdmvs-ablation").string();
    const std::vector<double> tol = ParseList(tolerances);
    Require(tol.size() == 2, "--tolerances: give two values");
    const PointCloud gt = ReadPly(gt_path);
    const bool has_gt_depth = fs::exists(fs::path(workspace) / "gt");
    struct Result {
      std::string label;
      double t1[3], t2[3], within1 = -1, seconds;
    };
    std::vector<Result> results;
    for (const Row& row : Rows()) {
      if (!rows_text.empty() && ("," + rows_text + ",").find("," + row.key + ",") == std::string::npos) continue;
      PatchMatchOptions o = FullSdMvsOptions();
      row.change(&o);
      WorkspaceOptions wo;
      wo.max_image_size = max_image_size;
      wo.bbox = bbox;
      wo.output_path = (fs::path(scratch) / row.key).string();
      fs::remove_all(wo.output_path);
      const Workspace ws = LoadWorkspace(workspace, wo);
      DepthStageOptions stage;
      stage.device = device;
      stage.quiet = true;
      stage.write_previews = false;
      const auto start = std::chrono::steady_clock::now();
      RunDepthStage(ws, o, stage);
      FusionOptions fo;
      RunFusion(ws, fo, true);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      CloudEvalOptions eo;
      eo.tolerances = tol;
      const CloudEvalResult eval = EvaluateCloud(ReadPly(ws.FusedPath()).points, gt.points, eo);
      Result r;
      r.label = row.label;
      r.seconds = seconds;
      const ToleranceResult& a = eval.per_tolerance[0];
      const ToleranceResult& b = eval.per_tolerance[1];
      r.t1[0] = a.accuracy; r.t1[1] = a.completeness; r.t1[2] = a.f1;
      r.t2[0] = b.accuracy; r.t2[1] = b.completeness; r.t2[2] = b.f1;
      if (has_gt_depth) r.within1 = EvaluateDepthMaps(workspace, "geometric", wo.output_path).back().within_1pct;
      results.push_back(r);
      nlohmann::json line = {{"row", row.key}, {"label", row.label}, {"seconds", seconds},
                             {"tolerances", tol}, {"accuracy", {r.t1[0], r.t2[0]}},
                             {"completeness", {r.t1[1], r.t2[1]}}, {"f1", {r.t1[2], r.t2[2]}},
                             {"depth_within_1pct", r.within1}};
      std::cout << line.dump() << std::endl;
    }
    std::printf("\n%-20s | %-24s | %-24s | %-8s | %s\n", "row", ("acc/comp/F1 @" + std::to_string(tol[0])).c_str(),
                ("acc/comp/F1 @" + std::to_string(tol[1])).c_str(), "depth<1%", "seconds");
    for (const Result& r : results) {
      std::printf("%-20s | %.3f / %.3f / %.3f    | %.3f / %.3f / %.3f    | %8.3f | %.0f\n", r.label.c_str(),
                  r.t1[0], r.t1[1], r.t1[2], r.t2[0], r.t2[1], r.t2[2], r.within1, r.seconds);
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
