#include "pipeline/run_report.h"

namespace sdmvs {

nlohmann::json ReconstructionOptionsJson(const ReconstructionOptions& s) {
  nlohmann::json options;
  options["general"] = OptionsJson(s.workspace_options, [](const auto& o, auto&& v) {
    VisitWorkspaceOptions(o, v);
  });
  options["general"].update(
      OptionsJson(s.stage, [](const auto& o, auto&& v) { VisitDepthStageOptions(o, v); }));
  options["PatchMatch"] =
      OptionsJson(s.patch_match, [](const auto& o, auto&& v) { VisitPatchMatchOptions(o, v); });
  options["Fusion"] =
      OptionsJson(s.fusion, [](const auto& o, auto&& v) { VisitFusionOptions(o, v); });
  options["Cleanup"] =
      OptionsJson(s.cleanup, [](const auto& o, auto&& v) { VisitCleanupOptions(o, v); });
  options["Mesh"] = OptionsJson(s.mesh, [](const auto& o, auto&& v) { VisitMeshOptions(o, v); });
  options["clean"] = s.run_clean;
  options["mesh"] = s.run_mesh;
  options["views"] = {s.stage.view_begin, s.stage.view_end};
  return options;
}

nlohmann::json DepthStageJson(const DepthStageReport& depth) {
  nlohmann::json json = {{"views_computed", depth.views_computed},
                         {"views_skipped", depth.views_skipped},
                         {"view_seconds", depth.view_seconds},
                         {"evaluations", depth.evaluations},
                         {"samples", depth.samples},
                         {"peak_device_bytes", depth.peak_device_bytes},
                         {"estimated_device_bytes", depth.memory.device_bytes},
                         {"estimated_host_bytes", depth.memory.host_bytes}};
  json["computed"] = nlohmann::json::array();
  for (const ViewPassRecord& r : depth.computed) {
    json["computed"].push_back({{"view", r.view}, {"pass", r.pass}, {"rank", r.rank},
                                {"seconds", r.seconds}, {"evaluations", r.evaluations}});
  }
  json["skipped"] = nlohmann::json::array();
  for (const ViewPassRecord& r : depth.skipped) {
    json["skipped"].push_back({{"view", r.view}, {"pass", r.pass}});
  }
  json["stale"] = nlohmann::json::array();
  for (const StalePass& r : depth.stale) {
    json["stale"].push_back({{"view", r.view}, {"pass", r.pass}, {"differs", r.why}});
  }
  json["weights"] = nlohmann::json::array();
  for (const PassWeights& w : depth.weights) {
    json["weights"].push_back({{"view", w.view}, {"pass", w.pass}, {"w_ms", w.w_ms},
                               {"w_rp", w.w_rp}, {"w_pc", w.w_pc}, {"em", w.em_log}});
  }
  return json;
}

nlohmann::json SupportPlaneJson(const SupportPlane& sp) {
  nlohmann::json j = {{"object_centric", sp.object_centric}, {"found", sp.found},
                      {"removed", sp.removed}, {"distance", sp.distance},
                      {"removal_distance", sp.removal_distance}};
  if (sp.found) {
    j["normal"] = {sp.normal.x(), sp.normal.y(), sp.normal.z()};
    j["offset"] = sp.offset;
    j["inliers"] = sp.inliers;
  }
  if (sp.removed) {
    j["removed_points"] = sp.removed_points;
  } else {
    j["reason"] = sp.reason;
  }
  return j;
}

nlohmann::json CleanupJson(const CleanupReport& report) {
  nlohmann::json steps = nlohmann::json::array();
  for (const CleanupStep& step : report.steps) {
    steps.push_back({{"name", step.name}, {"ran", step.ran}, {"points_in", step.points_in},
                     {"points_out", step.points_out}, {"seconds", step.seconds},
                     {"note", step.note}});
  }
  return {{"points_in", report.points_in}, {"points_out", report.points_out},
          {"seconds", report.seconds}, {"steps", steps}};
}

nlohmann::json MeshJson(const MeshReport& report) {
  return {{"method", report.method}, {"input_points", report.input_points},
          {"unusable_points", report.unusable_points}, {"duplicate_points", report.duplicate_points},
          {"isolated_points", report.isolated_points},
          {"meshed_points", report.meshed_points}, {"voxel", report.voxel},
          {"spacing", report.spacing}, {"faces_before_trim", report.faces_before_trim},
          {"trimmed_faces", report.trimmed_faces},
          {"removed_components", report.removed_components},
          {"removed_component_faces", report.removed_component_faces},
          {"vertices", report.vertices}, {"faces", report.faces},
          {"covered_share", report.covered_share},
          {"reconstruct_seconds", report.reconstruct_seconds}, {"seconds", report.seconds},
          {"path", report.path}};
}

}  // namespace sdmvs
