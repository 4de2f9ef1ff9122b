// The subcommands as library calls: banner, workspace, stage, summary line, report.
#include "sdmvs/pipeline/commands.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pipeline/html_report.h"
#include "pipeline/run_info.h"
#include "pipeline/run_report.h"
#include "sdmvs/io/colmap_dense_workspace.h"
#include "sdmvs/core/error.h"
#include "sdmvs/eval/depth_eval.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/util/atomic_file.h"
#include "sdmvs/util/byte_size.h"
#include "sdmvs/util/digest.h"
#include "sdmvs/util/folder_lock.h"
#include "sdmvs/util/process_memory.h"
#include "util/text_parse.h"

namespace sdmvs {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string Seconds(double seconds) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.2f s", seconds);
  return text;
}

bool CoversAllViews(const DepthStageOptions& stage, size_t num_views) {
  return stage.view_begin == 0 &&
         (stage.view_end < 0 || stage.view_end >= static_cast<int>(num_views));
}

void CheckViewRange(const DepthStageOptions& stage, size_t num_views) {
  const int n = static_cast<int>(num_views);
  if (stage.view_begin >= n || stage.view_end > n) {
    throw UsageError("--views " + std::to_string(stage.view_begin) + ":" +
                     (stage.view_end < 0 ? std::string() : std::to_string(stage.view_end)) +
                     ": the workspace has " + std::to_string(n) + " views (0:" +
                     std::to_string(n) + ")");
  }
}

// The output root without loading the model: --output_path or the workspace.
std::string OutputRoot(const ReconstructionOptions& s) {
  return s.workspace_options.output_path.empty() ? s.workspace : s.workspace_options.output_path;
}

std::string InRoot(const std::string& root, const char* name) {
  return (std::filesystem::path(root) / name).string();
}

// The start banner, a few lines (the options in force go to run.info, or here with
// --verbose); picks the depth device (`*device` is what the report names).
void PrintBanner(const ReconstructionOptions& s, const OptionGroups& groups, const Cluster& cluster,
                 DeviceInfo* device, std::string* device_line) {
  if (groups.depth) {
    const std::string spec = DeviceSpecForRank(s.stage.device, cluster.local_rank());
    *device = SelectDepthDevice(spec);
    *device_line = IsReferenceDevice(spec) ? DescribeDepthDevice(spec) : device->Describe();
  }
  if (s.quiet) return;
  std::cout << "sdmvs " << SDMVS_VERSION << "\n";
  if (groups.depth) std::cout << "device: " << *device_line << "\n";
  if (cluster.size() > 1) {
    std::cout << "MPI: " << cluster.size() << " ranks (rank 0 on " << cluster.host()
              << "; the report lists every rank's device)\n";
  }
  const std::string where = s.verbose ? std::string("below")
                                      : InRoot(OutputRoot(s), "run.info") + "; --verbose prints them";
  if (groups.depth) {
    std::cout << "method: " << s.method << ", preset " << s.preset << " (every option in force: "
              << where << ")\n";
  } else {
    std::cout << "options: every option in force: " << where << "\n";
  }
  // As INI sections, so that the text can be pasted into a --config file.
  if (s.verbose) std::cout << OptionsIni(s, groups);
  std::cout << std::flush;
}

// run.info in the output folder: the options of this command (rank 0, after the workspace
// and the output folder have been checked).
void WriteRunInfo(const Workspace& workspace, const ReconstructionOptions& s,
                  const OptionGroups& groups) {
  const std::string text = OptionsIni(s, groups);
  WriteFileAtomically(InRoot(workspace.output_root, "run.info"),
                      [&](std::ostream& out) { out << text; });
}

// The output folder as a COLMAP dense workspace (stereo/*.cfg, sparse/, images/), once the
// maps are there.
void WriteColmapFiles(const Workspace& workspace, const ReconstructionOptions& s) {
  const ColmapWorkspaceReport colmap = WriteColmapDenseWorkspace(workspace);
  if (!s.quiet) std::cout << colmap.Describe() << "\n";
}

// The output folder's lock (sdmvs/util/folder_lock.h), taken on rank 0 for the whole job: a
// shard's lock when the run covers part of the views (--views), else the whole folder's.
FolderLock LockOutputFolder(const ReconstructionOptions& s, const Workspace& workspace,
                            Cluster& cluster, const std::string& command, bool shard) {
  FolderLock lock;
  RunOnRoot(cluster, [&] {
    const int n = static_cast<int>(workspace.model.views.size());
    const int end = s.stage.view_end < 0 ? n : std::min(s.stage.view_end, n);
    lock = shard ? FolderLock::Acquire(workspace.output_root, command, s.stage.view_begin, end)
                 : FolderLock::Acquire(workspace.output_root, command);
    if (!lock.note().empty() && !s.quiet) std::cout << "lock: " << lock.note() << "\n" << std::flush;
  });
  return lock;
}

// What the report says about one output: where it is, the digest of its record and whether
// this run computed it, reused it (its record matched) or left it as it was although its record
// does not match (stale: e.g. mesh.ply of another cleaned.ply under --mesh false).
nlohmann::json OutputJson(const std::string& path, const std::string& digest, const std::string& state,
                          const std::string& why = "") {
  nlohmann::json json = {{"path", path}, {"digest", digest}, {"state", state}};
  if (!why.empty()) json["differs"] = why;
  return json;
}

// Resume of a cloud or mesh made from one input file: true when `output` and a digest record
// equal to `expected` are there. Prints why not when the output exists.
bool OutputMatches(const std::string& stage, const std::string& output, const DigestRecord& expected,
                   std::string* why) {
  if (!std::filesystem::is_regular_file(output)) return false;
  if (DigestMatches(output, expected, why)) {
    std::cout << stage << ": skipped, " << output << " matches this run's inputs and options\n";
    return true;
  }
  // A record names its input by digest: say which file changed rather than two digests.
  const std::string what = why->rfind("input ", 0) == 0 ? "another input" : *why;
  std::cout << stage << ": " << output << " was made from other inputs or options (" << what
            << "), computing it again\n";
  return false;
}

// The state of an output this run does not make (--clean false, --mesh false): absent,
// matching what the run would make, or stale.
void DescribeUnmade(nlohmann::json* outputs, const char* key, const std::string& path,
                    const DigestRecord& expected) {
  if (!std::filesystem::is_regular_file(path)) return;
  std::string why;
  const bool matches = DigestMatches(path, expected, &why);
  (*outputs)[key] = OutputJson(path, expected.Digest(), matches ? "reused" : "stale", why);
}

// Where fusion crops, for the banner: the box, and where it came from.
std::string DescribeRoi(const Workspace& workspace, const WorkspaceOptions& options) {
  if (!workspace.has_roi) {
    return options.roi == "none" ? std::string("none (--roi none: fused points are not cropped)")
                                 : "none (fused points are not cropped: " +
                                       std::to_string(workspace.roi_points) +
                                       " sparse points are too few for --roi sparse)";
  }
  std::ostringstream out;
  out << std::setprecision(6) << "fused points kept inside " << workspace.roi_min.x() << ","
      << workspace.roi_min.y() << "," << workspace.roi_min.z() << "," << workspace.roi_max.x()
      << "," << workspace.roi_max.y() << "," << workspace.roi_max.z();
  if (workspace.roi_source == "sparse") {
    out << " (from " << workspace.roi_points << " sparse points; --roi none keeps all)";
  } else {
    out << " (--bbox)";
  }
  return out.str();
}

Workspace LoadAndDescribe(const ReconstructionOptions& s) {
  const auto start = Clock::now();
  Workspace workspace = LoadWorkspace(s.workspace, s.workspace_options);
  if (!s.quiet) {
    std::cout << "workspace: " << workspace.root << " (" << workspace.format << ", "
              << workspace.model.views.size() << " views, " << workspace.model.points.size()
              << " sparse points), loaded in " << Seconds(SecondsSince(start)) << "\n"
              << "output: " << workspace.output_root << "\n"
              << "roi: " << DescribeRoi(workspace, s.workspace_options) << "\n"
              << std::flush;
  }
  return workspace;
}

// Flushed: whoever watches the log (or a test) knows that the depth stage is over.
void PrintDepthReport(const DepthStageReport& report) {
  std::cout << "depth: " << report.views_computed << " view passes computed, "
            << report.views_skipped << " skipped (outputs exist and match) in "
            << Seconds(report.seconds);
  if (report.ranks > 1) std::cout << " on " << report.ranks << " ranks";
  std::cout << std::endl;
}

// The memory estimate, after the workspace is loaded and before any work (part of the banner).
void PrintMemoryEstimate(const ReconstructionOptions& s, const DeviceInfo& device,
                         const Workspace& workspace, bool depth, bool fusion) {
  if (s.quiet) return;
  if (depth && s.patch_match.photometric_scale == "auto") {
    std::cout << "schedule: --PatchMatch.photometric_scale auto = "
              << ResolvePhotometricScale(workspace.model, s.patch_match).photometric_scale
              << " (2 when the largest working image has >= 1 megapixel and num_geom_passes >= 2)\n";
  }
  if (depth) {
    const DepthStageMemory memory =
        EstimateDepthStageMemory(workspace, s.patch_match, s.stage, s.stage.DeviceBudget(device));
    std::cout << "memory: " << memory.Describe();
    if (memory.passes > 0) {
      std::cout << "; device limit " << FormatBytes(s.stage.DeviceMemoryLimit(device))
                << (s.stage.max_device_memory == "auto"
                        ? std::string(" (its global memory; see --max_device_memory)")
                        : " (--max_device_memory " + s.stage.max_device_memory + ")");
    }
    std::cout << "\n";
  }
  if (fusion) {
    std::cout << "memory: fusion host up to "
              << FormatBytes(EstimateFusionHostBytes(workspace, s.fusion)) << "\n";
  }
  std::cout << std::flush;
}

// Fusion across the ranks when there are several (same bytes), else the one-pass path, which
// is faster in one process (no candidate files).
FusionReport Fuse(const Workspace& workspace, const ReconstructionOptions& s, Cluster& cluster) {
  return cluster.size() > 1 ? RunFusion(workspace, s.fusion, s.stage.overwrite, cluster)
                            : RunFusion(workspace, s.fusion, s.stage.overwrite);
}

void PrintFusionReport(const FusionReport& report) {
  if (report.support_plane_tested) {
    const SupportPlane& sp = report.support_plane;
    std::ostringstream line;
    line << std::setprecision(4);
    if (sp.removed) {
      line << "support plane: removed " << sp.removed_points << " points on or under the plane ("
           << sp.normal.x() << "," << sp.normal.y() << "," << sp.normal.z() << ") . X = " << sp.offset
           << " (up to " << sp.distance << " above it, " << sp.removal_distance
           << " under the object; --support_plane keep keeps them)";
    } else {
      line << "support plane: none removed (" << sp.reason << ")";
    }
    std::cout << line.str() << "\n";
  }
  if (report.sky_views > 0) {
    std::cout << "sky: " << report.sky_pixels << " map pixels of " << report.sky_views
              << " views are sky and make no point (--Fusion.sky keep keeps them)\n";
  }
  std::cout << "fused.ply: " << report.path << " (" << report.num_points << " points";
  if (report.seconds > 0) std::cout << ", fused in " << Seconds(report.seconds);
  std::cout << ")\n";
}

// The banner, the workspace and the --views check, on every rank: they fail alike everywhere
// (a missing file, a bad option), and then the job ends with one message.
Workspace Prepare(const ReconstructionOptions& s, Cluster& cluster, const OptionGroups& groups,
                  DeviceInfo* device) {
  const bool depth = groups.depth, fusion = groups.fusion;
  Workspace workspace;
  RunOnEveryRank(cluster, [&] {
    std::string device_line;
    PrintBanner(s, groups, cluster, device, &device_line);
    workspace = LoadAndDescribe(s);
    if (depth) CheckViewRange(s.stage, workspace.model.views.size());
    const size_t n = workspace.model.views.size();
    PrintMemoryEstimate(s, *device, workspace, depth,
                        fusion && (!depth || CoversAllViews(s.stage, n)));
    // A run that fuses checks fusion's memory before its depth stage, so that a workspace too
    // large for this host stops before hours of depth maps, not after.
    if (depth && fusion && CoversAllViews(s.stage, n) && cluster.size() == 1) {
      CheckFusionHostMemory(workspace);
    }
  });
  return workspace;
}

// Rank 0's end of `run`: the fusion summary, cleanup, meshing and the report.
int FinishRun(const ReconstructionOptions& s, const std::vector<std::string>& command,
              const Workspace& workspace, const DepthStageReport& depth, const FusionReport* fused,
              double load_seconds, Clock::time_point start, nlohmann::json peaks) {
  nlohmann::json report;
  report["version"] = SDMVS_VERSION;
  report["command"] = command;
  report["workspace"] = workspace.root;
  report["format"] = workspace.format;
  report["views"] = workspace.model.views.size();
  report["device"] = depth.device;
  report["ranks"] = depth.rank_devices;
  if (!depth.deformed_offset.empty()) report["deformed_offset"] = depth.deformed_offset;
  report["photometric_scale"] = depth.photometric_scale;
  report["roi"]["source"] = workspace.has_roi ? workspace.roi_source : std::string("none");
  if (workspace.has_roi) {
    report["roi"]["min"] = {workspace.roi_min.x(), workspace.roi_min.y(), workspace.roi_min.z()};
    report["roi"]["max"] = {workspace.roi_max.x(), workspace.roi_max.y(), workspace.roi_max.z()};
  }
  report["options"] = ReconstructionOptionsJson(s);
  report["seconds"]["load"] = load_seconds;
  report["seconds"]["depth"] = depth.seconds;
  report["depth"] = DepthStageJson(depth);

  const std::string report_path =
      (std::filesystem::path(workspace.output_root) / "sdmvs-report.json").string();
  nlohmann::json& outputs = report["outputs"];
  outputs["depth"] = {{"computed", depth.views_computed},
                      {"reused", depth.views_skipped},
                      {"stale_recomputed", depth.stale.size()}};
  if (fused != nullptr) {
    const FusionReport& fusion = *fused;
    PrintFusionReport(fusion);
    report["seconds"]["fusion"] = fusion.seconds;
    report["estimated_fusion_host_bytes"] = EstimateFusionHostBytes(workspace, s.fusion);
    report["points"] = fusion.num_points;
    if (fusion.support_plane_tested) {
      report["roi"]["support_plane"] = SupportPlaneJson(fusion.support_plane);
    }
    report["fused_path"] = fusion.path;
    outputs["fused"] = OutputJson(fusion.path, fusion.digest, fusion.reused ? "reused" : "computed",
                                  fusion.stale);
    // Clean and mesh; an output whose digest record matches is kept unless --overwrite.
    std::string surface_input = fusion.path;
    const std::string cleaned = InRoot(workspace.output_root, "cleaned.ply");
    if (s.run_clean) {
      const DigestRecord expected = CleanupRecord(fusion.path, s.cleanup);
      std::string why;
      if (!s.stage.overwrite && OutputMatches("cleanup", cleaned, expected, &why)) {
        outputs["cleaned"] = OutputJson(cleaned, expected.Digest(), "reused");
      } else {
        ResetPeakResidentBytes();
        const CleanupReport cleanup = RunCleanup(fusion.path, cleaned, s.cleanup);
        peaks["clean"] = PeakResidentBytes();
        report["seconds"]["clean"] = cleanup.seconds;
        report["cleanup"] = CleanupJson(cleanup);
        outputs["cleaned"] = OutputJson(cleaned, cleanup.digest, "computed", why);
      }
      report["cleaned_path"] = cleaned;
      surface_input = cleaned;
    } else {
      DescribeUnmade(&outputs, "cleaned", cleaned, CleanupRecord(fusion.path, s.cleanup));
    }
    const std::string mesh_path = InRoot(workspace.output_root, "mesh.ply");
    const DigestRecord mesh_expected = MeshRecord(surface_input, s.mesh);
    // The header's count: the mesh stage reads the cloud itself.
    const uint64_t surface_points = s.run_mesh ? ReadPlyVertexCount(surface_input) : 0;
    if (s.run_mesh && surface_points < kMinMeshPoints) {
      std::cout << "mesh: skipped, " << surface_input << " has " << surface_points
                << " points, fewer than the " << kMinMeshPoints << " a surface needs\n";
      report["mesh"] = {{"skipped", "the cloud has " + std::to_string(surface_points) + " points"}};
      DescribeUnmade(&outputs, "mesh", mesh_path, mesh_expected);
    } else if (s.run_mesh) {
      std::string why;
      if (!s.stage.overwrite && OutputMatches("mesh", mesh_path, mesh_expected, &why)) {
        outputs["mesh"] = OutputJson(mesh_path, mesh_expected.Digest(), "reused");
      } else {
        try {
          ResetPeakResidentBytes();
          const MeshReport mesh = RunMeshing(surface_input, mesh_path, s.mesh);
          peaks["mesh"] = PeakResidentBytes();
          report["seconds"]["mesh"] = mesh.seconds;
          report["mesh"] = MeshJson(mesh);
          outputs["mesh"] = OutputJson(mesh_path, mesh.digest, "computed", why);
        } catch (const Error& e) {
          // The outputs before the mesh are complete; the report says so, and what failed.
          report["mesh"] = {{"error", e.what()}};
          report["peak_host_bytes"] = peaks;
          report["seconds"]["total"] = SecondsSince(start);
          WriteFileAtomically(report_path, [&](std::ostream& out) { out << report.dump(2) << "\n"; });
          throw;
        }
      }
      report["mesh_path"] = mesh_path;
    } else {
      DescribeUnmade(&outputs, "mesh", mesh_path, mesh_expected);
    }
  } else {
    std::cout << "fusion: skipped, --views " << s.views << " covers only part of the "
              << workspace.model.views.size()
              << " views; run 'sdmvs fuse' when every shard is done\n";
    report["points"] = nullptr;
  }
  // Each stage's peak resident memory (the peak is reset when a stage starts; where the kernel
  // refuses, the figures are cumulative).
  report["peak_host_bytes"] = peaks;
  const double total = SecondsSince(start);
  report["seconds"]["total"] = total;
  WriteFileAtomically(report_path, [&](std::ostream& out) { out << report.dump(2) << "\n"; });
  std::cout << "report: " << report_path << "\n";
  if (s.html_report) {
    const auto html_start = Clock::now();
    const std::string html_path = InRoot(workspace.output_root, "report.html");
    WriteHtmlReport(html_path, workspace, report, OptionsIni(s, {true, true, true}),
                    s.fusion.input_type);
    std::cout << "report.html: " << html_path << " (in " << Seconds(SecondsSince(html_start))
              << ")\n";
  }
  std::cout << "total: " << Seconds(SecondsSince(start)) << "\n";
  return 0;
}

// Default mesh input: cleaned.ply when `sdmvs clean` made one, else fused.ply.
std::string DefaultMeshInput(const std::string& root) {
  const std::string cleaned = InRoot(root, "cleaned.ply");
  return std::filesystem::is_regular_file(cleaned) ? cleaned : InRoot(root, "fused.ply");
}

std::vector<double> ParseTolerances(const std::string& text) {
  std::vector<double> values;
  for (const std::string& item : text::SplitList(text, /*keep_empty=*/true)) {
    size_t used = 0;
    double value = 0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) {
      throw UsageError("--tolerances '" + text +
                       "': expected comma-separated numbers, e.g. 0.0005,0.001,0.002");
    }
    values.push_back(value);
  }
  return values;
}

}  // namespace

void ParseViewRange(const std::string& text, DepthStageOptions* stage) {
  if (text.empty()) return;
  const std::string usage =
      "--views '" + text + "': expected i:j (first view, one past the last), e.g. 0:10";
  const size_t colon = text.find(':');
  if (colon == std::string::npos) throw UsageError(usage);
  const std::string first = text.substr(0, colon), last = text.substr(colon + 1);
  auto parse = [&](const std::string& part, int fallback) {
    if (part.empty()) return fallback;
    size_t used = 0;
    int value = 0;
    try {
      value = std::stoi(part, &used);
    } catch (const std::exception&) {
      throw UsageError(usage);
    }
    if (used != part.size() || value < 0) throw UsageError(usage);
    return value;
  };
  stage->view_begin = parse(first, 0);
  stage->view_end = parse(last, -1);
  if (stage->view_end != -1 && stage->view_end <= stage->view_begin) {
    throw UsageError("--views '" + text + "': the range is empty (j must be greater than i)");
  }
}

int RunDepthCommand(ReconstructionOptions& s, Cluster& cluster) {
  DeviceInfo device;
  const OptionGroups groups{true, false, false};
  const Workspace workspace = Prepare(s, cluster, groups, &device);
  const FolderLock lock = LockOutputFolder(s, workspace, cluster, "depth",
                                           !CoversAllViews(s.stage, workspace.model.views.size()));
  const DepthStageReport report = RunDepthStage(workspace, s.patch_match, s.stage, cluster);
  if (cluster.IsRoot()) {
    PrintDepthReport(report);
    WriteRunInfo(workspace, s, groups);
    WriteColmapFiles(workspace, s);
  }
  return 0;
}

int RunFuseCommand(ReconstructionOptions& s, Cluster& cluster) {
  DeviceInfo device;
  const OptionGroups groups{false, true, false};
  const Workspace workspace = Prepare(s, cluster, groups, &device);
  const FolderLock lock = LockOutputFolder(s, workspace, cluster, "fuse", false);
  const FusionReport report = Fuse(workspace, s, cluster);
  if (cluster.IsRoot()) {
    PrintFusionReport(report);
    WriteRunInfo(workspace, s, groups);
  }
  return 0;
}

int RunPipeline(ReconstructionOptions& s, const std::vector<std::string>& command,
                Cluster& cluster) {
  const auto start = Clock::now();
  DeviceInfo device;
  const OptionGroups groups{true, true, true};
  const Workspace workspace = Prepare(s, cluster, groups, &device);
  const bool all_views = CoversAllViews(s.stage, workspace.model.views.size());
  const FolderLock lock = LockOutputFolder(s, workspace, cluster, "run", !all_views);
  // The report describes the outputs of the run that wrote it: an older one goes before any of
  // them changes (a run that fails half way then leaves none rather than a wrong one).
  RunOnRoot(cluster, [&] {
    std::error_code ignored;
    std::filesystem::remove(InRoot(workspace.output_root, "sdmvs-report.json"), ignored);
  });
  const double load_seconds = SecondsSince(start);

  nlohmann::json peaks;
  ResetPeakResidentBytes();
  const DepthStageReport depth = RunDepthStage(workspace, s.patch_match, s.stage, cluster);
  peaks["depth"] = PeakResidentBytes();
  // Printed (and flushed) before fusion starts, so a log watcher knows which stage is running.
  if (cluster.IsRoot()) {
    PrintDepthReport(depth);
    WriteRunInfo(workspace, s, groups);
    WriteColmapFiles(workspace, s);
  }
  if (all_views) {
    ResetPeakResidentBytes();
    const FusionReport fusion = Fuse(workspace, s, cluster);
    peaks["fusion"] = PeakResidentBytes();
    // Cleanup, meshing and the report are rank 0's; the other ranks are done.
    if (!cluster.IsRoot()) return 0;
    return FinishRun(s, command, workspace, depth, &fusion, load_seconds, start, peaks);
  }
  if (!cluster.IsRoot()) return 0;
  return FinishRun(s, command, workspace, depth, nullptr, load_seconds, start, peaks);
}

// The lock of the folder a clean or mesh output goes to.
FolderLock LockFolderOf(const std::string& output, const std::string& command, bool quiet) {
  const std::string folder = std::filesystem::path(output).parent_path().string();
  FolderLock lock = FolderLock::Acquire(folder.empty() ? "." : folder, command);
  if (!lock.note().empty() && !quiet) std::cout << "lock: " << lock.note() << "\n";
  return lock;
}

int RunCleanCommand(const ReconstructionOptions& s) {
  if (!s.quiet) s.cleanup.Print();
  const std::string root = OutputRoot(s);
  const std::string output = s.output_file.empty() ? InRoot(root, "cleaned.ply") : s.output_file;
  const FolderLock lock = LockFolderOf(output, "clean", s.quiet);
  RunCleanup(s.input_path.empty() ? InRoot(root, "fused.ply") : s.input_path, output, s.cleanup);
  return 0;
}

int RunMeshCommand(const ReconstructionOptions& s) {
  if (!s.quiet) s.mesh.Print();
  const std::string root = OutputRoot(s);
  const std::string output = s.output_file.empty() ? InRoot(root, "mesh.ply") : s.output_file;
  const FolderLock lock = LockFolderOf(output, "mesh", s.quiet);
  RunMeshing(s.input_path.empty() ? DefaultMeshInput(root) : s.input_path, output, s.mesh);
  return 0;
}

int RunEvalCommand(EvalCommandOptions& e) {
  if (!e.depth_workspace.empty()) {
    if (!e.reconstruction.empty()) {
      throw UsageError("sdmvs eval: give either <cloud> <gt> or --depth_maps <workspace>, not both");
    }
    const std::vector<DepthEvalResult> results =
        EvaluateDepthMaps(e.depth_workspace, e.kind, e.output_path);
    PrintDepthEval(results);
    const std::string json =
        e.json.empty() ? InRoot(e.output_path.empty() ? e.depth_workspace : e.output_path,
                                "depth_eval.json")
                       : e.json;
    const std::string text = DepthEvalToJson(results) + "\n";
    WriteFileAtomically(json, [&](std::ostream& out) { out << text; });
    std::cout << "Wrote " << json << "\n";
    return 0;
  }
  if (e.reconstruction.empty() || e.gt.empty()) {
    throw UsageError("sdmvs eval: expected <cloud.ply> <gt.ply> --tolerances a,b,c, or "
                     "--depth_maps <workspace> (see 'sdmvs eval --help')");
  }
  if (!e.tolerances.empty()) e.cloud.tolerances = ParseTolerances(e.tolerances);
  std::string json = e.json;
  if (json.empty()) {
    json = (std::filesystem::path(e.reconstruction).replace_extension("").string()) + ".eval.json";
  }
  RunCloudEval(e.reconstruction, e.gt, e.cloud, json);
  return 0;
}

int RunExportCommand(ExportCommandOptions& e) {
  e.options.formats = text::SplitList(e.formats);
  e.options.maps = text::SplitList(e.maps);
  RunExportDepth(e.workspace, e.options, e.output_root);
  return 0;
}

int RunRenderCommand(RenderCommandOptions& r) {
  Require(!r.cloud.empty(), "sdmvs render: expected a point cloud (.ply)");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(r.cloud, ec)) {
    throw Error("sdmvs render: cannot read '" + r.cloud + "': no such file");
  }
  const std::string workspace_path =
      r.workspace.empty() ? std::filesystem::path(r.cloud).parent_path().string() : r.workspace;
  Require(r.width >= 16 && r.width <= 16384, "--width " + std::to_string(r.width) + ": must be in 16..16384 pixels");
  Require(r.height == 0 || (r.height >= 16 && r.height <= 16384),
          "--height " + std::to_string(r.height) + ": must be 0 (from the camera) or in 16..16384 pixels");
  r.splat.Check();
  Require(std::isfinite(r.roll) && std::abs(r.roll) <= 360, "--roll must be in [-360, 360] degrees");
  Require(r.margin >= 0 && r.margin < 0.5, "--margin must be in [0, 0.5)");
  WorkspaceOptions workspace_options = r.workspace_options;
  workspace_options.roi = "none";
  const Workspace workspace = LoadWorkspace(workspace_path.empty() ? "." : workspace_path, workspace_options);
  int view = workspace.model.FindView(r.view);
  if (view < 0) {
    size_t used = 0;
    try {
      view = std::stoi(r.view, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    const int n = static_cast<int>(workspace.model.views.size());
    if (used != r.view.size() || view < 0 || view >= n) {
      throw UsageError("--view '" + r.view + "': expected a view index 0.." + std::to_string(n - 1) +
                       " or an image name of the workspace (e.g. '" + workspace.model.views[0].name + "')");
    }
  }
  const PointCloud cloud = ReadPly(r.cloud);
  Require(!cloud.points.empty(), "sdmvs render: '" + r.cloud + "' has no points");
  Camera camera = workspace.model.views[view].camera;
  if (r.roll != 0) {
    // Turning the camera about its viewing axis by +roll turns the image by -roll.
    const double a = r.roll * 3.14159265358979323846 / 180.0;
    Eigen::Matrix3d turn;
    turn << std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1;
    camera.R = turn * camera.R;
    camera.t = turn * camera.t;
  }
  const int height = r.height > 0 ? r.height
                                  : std::max(16, static_cast<int>(std::lround(
                                                     static_cast<double>(camera.height) * r.width / camera.width)));
  const Camera render_camera = r.fit ? FitCameraToCloud(camera, cloud, r.width, height, r.margin)
                                     : camera.Resized(r.width, height);
  const SplatImage image = SplatPoints(cloud, render_camera, r.splat);
  std::string output = r.output;
  if (output.empty()) {
    output = std::filesystem::path(r.cloud).replace_extension("").string() + "." +
             std::to_string(view) + ".png";
  }
  const std::vector<uint8_t> png = EncodeRgbPng(image.width, image.height, image.rgb);
  WriteFileAtomically(output, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
  std::cout << "render: " << output << " (" << image.width << "x" << image.height << ", "
            << image.points_drawn << " of " << cloud.points.size() << " points from view "
            << view << " '" << workspace.model.views[view].name << "', "
            << std::fixed << std::setprecision(1) << 100 * image.Coverage(r.splat.background)
            << " % of pixels covered, " << png.size() / 1024 << " KiB)\n";
  return 0;
}

int RunDevicesCommand(bool check, bool peak) {
  const std::vector<DeviceInfo> devices = ListDevices();
  if (devices.empty()) {
    std::cerr << "error: no OpenCL device found; install pocl-opencl-icd\n";
    return 1;
  }
  int failures = 0;
  for (const DeviceInfo& device : devices) {
    std::cout << device.Describe() << "\n" << std::flush;
    if (peak) {
      try {
        const DevicePeak measured = MeasurePeakGflops(device);
        std::printf("  peak: %.1f GFLOP/s fp32 multiply-add (%.3g flop in %.3f s)\n",
                    measured.gflops, measured.flops, measured.seconds);
        std::fflush(stdout);
      } catch (const std::exception& e) {
        std::cout << "  peak FAILED: " << e.what() << "\n" << std::flush;
        ++failures;
      }
    }
    if (!check) continue;
    try {
      std::cout << "  check: " << CheckDevice(device) << "\n" << std::flush;
    } catch (const std::exception& e) {
      std::cout << "  check FAILED: " << e.what() << "\n" << std::flush;
      ++failures;
    }
  }
  if (failures > 0) {
    std::cerr << "error: " << failures << " of " << devices.size()
              << " devices failed the self-check\n";
    return 1;
  }
  return 0;
}

void RequireOneProcess(const std::string& subcommand) {
  const int ranks = LaunchedRanks();
  if (ranks > 1) {
    throw UsageError("sdmvs " + subcommand + " runs in one process, but it was launched as " +
                     std::to_string(ranks) + " ranks: start it without mpirun / srun (only run, "
                     "depth and fuse spread over ranks)");
  }
}

int RunOnCluster(bool mpi_flag, const ClusterOptions& cluster_options,
                 ReconstructionOptions* options, const std::function<int(Cluster&)>& command) {
  const bool mpi = mpi_flag || LaunchedRanks() > 1 || (LaunchedRanks() == 1 && MpiBuilt());
  if (!mpi) {
    std::unique_ptr<Cluster> single = MakeSingleProcessCluster();
    return command(*single);
  }
  if (!MpiBuilt()) {
    std::string how = "--mpi";
    if (LaunchedRanks() > 1) how = std::to_string(LaunchedRanks()) + " ranks (mpirun / srun)";
    throw UsageError(how + ": this sdmvs was built without MPI (SDMVS_WITH_MPI=OFF); install "
                     "libopenmpi-dev and rebuild, or run one process (--views i:j shards "
                     "without MPI)");
  }
  std::unique_ptr<Cluster> cluster = StartMpiCluster(cluster_options);
  if (!cluster->IsRoot()) {
    options->quiet = true;  // rank 0 prints for the job
    options->stage.quiet = true;
  }
  try {
    return command(*cluster);
  } catch (const JobError& e) {
    std::cout << std::flush;
    if (cluster->IsRoot()) std::cerr << std::string("error: ") + e.what() + "\n" << std::flush;
    return 1;
  } catch (const std::exception& e) {
    std::cout << std::flush;
    if (cluster->size() == 1) throw;
    // When every rank fails alike (a missing workspace, say), rank 0 aborts first and its line
    // is the only one; a rank that fails alone speaks after this short wait.
    if (!cluster->IsRoot()) std::this_thread::sleep_for(std::chrono::seconds(2));
    // One write: mpirun forwards stderr in pieces, and a split line gets interleaved.
    const std::string line = "error: rank " + std::to_string(cluster->rank()) + " (" +
                             cluster->host() + "): " + e.what() + "\n";
    std::cerr << line << std::flush;
    cluster->Abort(1);
  }
  return 1;  // not reached: Abort ends the process
}

}  // namespace sdmvs
