// The library entry points of the sdmvs subcommands: each takes the options the command line
// (or a --config file) set and does the whole subcommand, printing its banner, progress and
// summary lines to stdout and writing its outputs. apps/sdmvs.cpp only parses flags into these
// structs and calls one of them. Errors are thrown as Error (exit 1) or UsageError (exit 2).
#pragma once
#include <string>
#include <vector>

#include "sdmvs/cl/devices.h"
#include "sdmvs/dist/cluster.h"
#include "sdmvs/eval/cloud_eval.h"
#include "sdmvs/geometry/point_cleanup.h"
#include "sdmvs/geometry/surface.h"
#include "sdmvs/io/depth_export.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "sdmvs/mvs/depth/patch_match_options.h"
#include "sdmvs/mvs/fusion/fusion.h"
#include "sdmvs/render/point_splatter.h"

namespace sdmvs {

// run, depth, fuse, clean and mesh: one workspace and the options of every stage.
struct ReconstructionOptions {
  std::string workspace;            // the workspace folder as given
  WorkspaceOptions workspace_options;
  PatchMatchOptions patch_match;
  FusionOptions fusion;
  DepthStageOptions stage;          // device, memory limit, --views, --overwrite, masks
  CleanupOptions cleanup;
  MeshOptions mesh;
  bool run_clean = true;            // run: clean fused.ply into cleaned.ply
  bool run_mesh = true;             // run: mesh the (cleaned) cloud into mesh.ply
  std::string input_path;           // clean / mesh: input file (default in the workspace)
  std::string output_file;          // clean / mesh: output file (default in the workspace)
  std::string views;                // --views i:j as given ("" = all), for messages
  std::string method = "acmmp";     // --method, as the banner names it
  std::string preset = "default";   // --preset, as the banner names it
  bool quiet = false;               // no banner, no per-view lines
  bool verbose = false;             // the banner also prints every option in force
  bool html_report = true;          // run: write <output>/report.html
};

// Parses "i:j" (first view, one past the last; either may be empty) into
// stage->view_begin / view_end; "" leaves them. Throws UsageError naming --views.
void ParseViewRange(const std::string& text, DepthStageOptions* stage);

// sdmvs run: depth maps, fusion into fused.ply, cleanup, meshing and sdmvs-report.json.
// `command` is the command line, recorded in the report. Returns the exit code.
int RunPipeline(ReconstructionOptions& options, const std::vector<std::string>& command,
                Cluster& cluster);
// sdmvs depth: the depth and normal maps only.
int RunDepthCommand(ReconstructionOptions& options, Cluster& cluster);
// sdmvs fuse: existing depth maps into fused.ply.
int RunFuseCommand(ReconstructionOptions& options, Cluster& cluster);
// sdmvs clean: fused.ply (or input_path) into cleaned.ply (or output_file).
int RunCleanCommand(const ReconstructionOptions& options);
// sdmvs mesh: cleaned.ply, else fused.ply (or input_path) into mesh.ply (or output_file).
int RunMeshCommand(const ReconstructionOptions& options);

// Runs `command` on a cluster: MPI when `mpi` (--mpi) is set or a launcher started this
// process, else this process alone. Ranks other than 0 get options->quiet (rank 0 prints for
// the job). In an MPI job an error every rank agreed on (JobError) is printed by rank 0 and MPI
// shuts down cleanly; any other error was seen by one rank alone, possibly while the others
// wait for it, so it is printed with the rank's name and the whole job is aborted.
int RunOnCluster(bool mpi, const ClusterOptions& cluster_options, ReconstructionOptions* options,
                 const std::function<int(Cluster&)>& command);

// Throws UsageError when this process is one rank of several: the subcommands other than run,
// depth and fuse run in one process.
void RequireOneProcess(const std::string& subcommand);

// sdmvs eval: a cloud or mesh against a GT cloud or mesh, or depth maps against gt/.
struct EvalCommandOptions {
  std::string reconstruction;   // cloud or mesh file
  std::string gt;               // cloud or mesh file
  std::string tolerances;       // "a,b,c" in scene units; "" = CloudEvalOptions' defaults
  CloudEvalOptions cloud;
  std::string depth_workspace;  // --depth_maps: evaluate depth maps against <ws>/gt/
  std::string kind = "geometric";  // --depth_maps: geometric | photometric
  std::string output_path;      // where stereo/ is for --depth_maps (default the workspace)
  std::string json;             // --json: result file (default beside the input)
};
int RunEvalCommand(EvalCommandOptions& options);

// sdmvs export-depth.
struct ExportCommandOptions {
  std::string workspace;
  ExportDepthOptions options;
  std::string formats = "png16";  // comma-separated: png16, pfm, npy, preview
  std::string maps = "depth";     // comma-separated: depth, normal, cost
  std::string output_root;        // --output_path: where stereo/ is
};
int RunExportCommand(ExportCommandOptions& options);

// sdmvs render: a point cloud drawn from one of a workspace's cameras into a PNG by the CPU
// point splatter (sdmvs/render/point_splatter.h).
struct RenderCommandOptions {
  std::string cloud;                 // .ply point cloud (fused.ply, cleaned.ply)
  std::string workspace;             // where the cameras come from ("" = the cloud's folder)
  WorkspaceOptions workspace_options;  // --image_path, --sparse_path, --input_format
  std::string view = "0";            // the camera: a view index or an image name
  std::string output;                // .png ("" = <cloud without .ply>.<view>.png)
  int width = 640;                   // pixels
  int height = 0;                    // pixels; 0 = width times the camera's aspect ratio
  bool fit = false;                  // zoom the camera onto the cloud (FitCameraToCloud)
  double margin = 0.05;              // --fit: frame fraction left free on each side
  double roll = 0;                   // degrees: the camera turned about its viewing axis
                                     // (90 for images taken with the camera on its side)
  SplatOptions splat;                // point size, background
};
int RunRenderCommand(RenderCommandOptions& options);

// sdmvs devices: lists the OpenCL devices; `check` builds and runs a kernel on each, `peak`
// measures each one's fp32 multiply-add rate. Returns 1 when none is found or a check fails.
int RunDevicesCommand(bool check, bool peak);

}  // namespace sdmvs
