// The depth stage of a reconstruction: for every view of a Workspace, PatchMatch on the chosen
// OpenCL device (photometric pass, then geometric passes that read the other views' latest
// maps), written as COLMAP depth/normal/cost maps under <output>/stereo/.
#pragma once
#include <string>
#include <vector>

#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/patch_match_options.h"
#include "sdmvs/seg/instance_masks.h"

namespace sdmvs {

struct DepthStageOptions {
  // auto | cpu | gpu | <platform>:<device> | reference (the scalar C++ twin of the kernels,
  // single-threaded and slow: for cross-device checks on small images)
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

struct DepthStageReport {
  std::string device;                 // DeviceInfo::Describe()
  int views_computed = 0;
  int views_skipped = 0;              // resumed: outputs already valid
  double seconds = 0;                 // wall time of the whole stage
  std::vector<double> view_seconds;   // per computed view and pass, in order
  double evaluations = 0;             // hypothesis x source cost evaluations (all passes)
  uint64_t peak_device_bytes = 0;
  std::vector<PassWeights> weights;   // per computed view pass, in order
};

// True for --device reference.
bool IsReferenceDevice(const std::string& spec);
// The banner line of the depth stage's device: DeviceInfo::Describe() of the OpenCL device
// `spec` selects, or the reference's description.
std::string DescribeDepthDevice(const std::string& spec);

DepthStageReport RunDepthStage(const Workspace& workspace, const PatchMatchOptions& options,
                               const DepthStageOptions& stage);

}  // namespace sdmvs
