// The depth stage of a reconstruction: for every view of a Workspace, PatchMatch on the chosen
// OpenCL device (photometric pass, then geometric passes that read the other views' latest
// maps), written as COLMAP depth/normal/cost maps under <output>/stereo/. With a Cluster, the
// views of each pass are spread over the ranks of an MPI job (results stay byte-identical).
#pragma once
#include <string>
#include <vector>

#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/patch_match_options.h"
#include "sdmvs/seg/instance_masks.h"

namespace sdmvs {

class Cluster;

struct DepthStageOptions {
  // auto | cpu | gpu | gpu:<n> | <platform>:<device>, or a comma-separated list of those:
  // the node-local rank r of an MPI job takes entry r mod count (one rank per device).
  std::string device = "auto";
  bool overwrite = false;       // recompute views whose outputs already exist and are valid
  int view_begin = 0;           // first view index of this shard (--views i:j)
  int view_end = -1;            // one past the last view index; -1 = all
  bool write_previews = true;   // stereo/previews/<name>.depth.png
  bool quiet = false;           // no per-view lines
  SegmentationOptions segmentation;  // instance masks, when the PatchMatch options use them
};

// The weights one pass of one view ran with (after its M-step when EM is on).
struct PassWeights {
  std::string view;   // image name
  int pass = 0;       // 0 photometric, 1.. geometric
  float w_ms = 0, w_rp = 0, w_pc = 0;
  std::string em_log;  // the M-step's line ("" without EM)
};

// One view pass the stage computed or skipped.
struct ViewPassRecord {
  std::string view;    // image name
  int pass = 0;        // 0 photometric, 1.. geometric
  int rank = 0;        // rank that computed it (0 in a single process)
  double seconds = 0;  // PatchMatch seconds; 0 when skipped
  double evaluations = 0;  // hypothesis x source cost evaluations; 0 when skipped
};

struct DepthStageReport {
  std::string device;                 // DeviceInfo::Describe() (of this rank)
  int views_computed = 0;
  int views_skipped = 0;              // resumed: outputs already valid
  double seconds = 0;                 // wall time of the whole stage
  std::vector<double> view_seconds;   // per computed view and pass, in order
  double evaluations = 0;             // hypothesis x source cost evaluations (all passes)
  uint64_t peak_device_bytes = 0;
  std::vector<PassWeights> weights;   // per computed view pass, in order
  // The fields below, like the per-view ones above, cover every rank on rank 0 of an MPI job
  // and are empty on the other ranks; "in order" means by pass, then view.
  std::vector<ViewPassRecord> computed;  // in order
  std::vector<ViewPassRecord> skipped;   // resumed (outputs already valid), in order
  int ranks = 1;                         // processes of the job
  std::vector<std::string> rank_devices;  // per rank: "<host>: <device>"
};

DepthStageReport RunDepthStage(const Workspace& workspace, const PatchMatchOptions& options,
                               const DepthStageOptions& stage);
// The same on every rank of `cluster` (sdmvs/dist/cluster.h): rank 0 plans each pass (which
// view passes are done), the views are handed out one at a time, and a pass ends when all of
// its views are written. Every rank must call it with the same arguments.
DepthStageReport RunDepthStage(const Workspace& workspace, const PatchMatchOptions& options,
                               const DepthStageOptions& stage, Cluster& cluster);

}  // namespace sdmvs
