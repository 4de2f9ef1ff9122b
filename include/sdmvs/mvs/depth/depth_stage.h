// The depth stage of a reconstruction: for every view of a Workspace, PatchMatch on the chosen
// OpenCL device or the scalar C++ reference (photometric pass, then geometric passes that read
// the other views' latest maps), written as COLMAP depth/normal/cost maps under
// <output>/stereo/. With a Cluster, the views of each pass are spread over the ranks of an MPI
// job (results stay byte-identical).
#pragma once
#include <map>
#include <cstdint>
#include <string>
#include <vector>

#include "sdmvs/cl/devices.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/patch_match.h"
#include "sdmvs/mvs/depth/patch_match_options.h"
#include "sdmvs/seg/instance_masks.h"

namespace sdmvs {

class Cluster;

struct DepthStageOptions {
  // auto | cpu | gpu | gpu:<n> | <platform>:<device> | reference, or a comma-separated list
  // of those: the node-local rank r of an MPI job takes entry r mod count (one rank per
  // device). reference is the scalar C++ twin of the kernels, single-threaded and slow: for
  // cross-device checks on small images.
  std::string device = "auto";
  // Bytes of device memory one view pass may use: a count with an optional K/M/G/T suffix
  // (powers of 1024, e.g. "2G"), or "auto" = the device's global memory (the host's memory
  // for reference). The stage refuses to start when its estimate (EstimateDepthStageMemory)
  // exceeds it.
  std::string max_device_memory = "auto";
  bool overwrite = false;       // recompute views whose outputs already exist and are valid
  int view_begin = 0;           // first view index of this shard (--views i:j)
  int view_end = -1;            // one past the last view index; -1 = all
  bool write_previews = true;   // stereo/previews/<name>.depth.png
  bool quiet = false;           // no per-view lines
  SegmentationOptions segmentation;  // instance masks, when the PatchMatch options use them

  void Check() const;  // throws Error naming the option (--max_device_memory, --views, --device)
  void Print() const;  // "  name = value" for the fields of VisitDepthStageOptions
  // The byte limit for `device`: max_device_memory, or its global memory for "auto".
  uint64_t DeviceMemoryLimit(const DeviceInfo& device) const;
  // DeviceMemoryLimit and the device's largest allocation (the limit where it reports none).
  DeviceMemoryBudget DeviceBudget(const DeviceInfo& device) const;
};

// Calls visit(name, field, help) for the fields that are plain --<name> flags and [general]
// INI keys (the others have their own spellings: --views, --overwrite, --segmentation, ...).
template <typename Options, typename Visitor>
void VisitDepthStageOptions(Options& o, Visitor&& visit) {
  visit("device", o.device,
        "auto | cpu | gpu | gpu:<n> | <platform>:<device> | reference (scalar C++ twin of the "
        "kernels, slow: for small images), or a comma-separated list: rank r of a node takes "
        "entry r mod count (e.g. gpu:0,gpu:1)");
  visit("max_device_memory", o.max_device_memory,
        "device memory one view pass may use: bytes, or with a K/M/G suffix (2G); auto = the "
        "device's global memory. The run stops before any work when its estimate exceeds it");
  visit("write_previews", o.write_previews, "write stereo/previews/<name>.depth.png (true | false)");
}

// Memory the depth stage (and the fusion after it) will need, estimated before any work from
// the cameras, the source lists and the options. Device buffers are freed after every view
// pass, so the device figure is the largest single pass.
struct DepthStageMemory {
  uint64_t device_bytes = 0;      // the largest view pass
  uint64_t largest_buffer = 0;    // the largest single buffer of any pass
  std::string view;               // image name of the largest pass ("" when nothing to do)
  int pass = 0;                   // its pass: 0 photometric, 1.. geometric
  std::string pass_name;          // that pass as the progress lines name it ("geometric pass 1")
  std::string breakdown;          // PatchMatchBuffers::Describe() of that pass
  uint64_t host_bytes = 0;        // host: images and previous-pass maps the stage keeps
  int passes = 0;                 // view passes the estimate covers

  std::string Describe() const;   // one line, e.g. "device up to 12.3 MiB per view pass (...)"
};

// Covers the view passes of [view_begin, view_end) that are still to do (all with
// overwrite). Throws nothing for big numbers; see CheckDepthStageMemory. This, the check and
// RunDepthStage resolve --PatchMatch.photometric_scale auto for `workspace` themselves.
// `budget`: the device's (DepthStageOptions::DeviceBudget), so an M-step pass is counted
// without its kept source costs where they would not fit (PatchMatchPassShape::FitToBudget);
// the default counts them everywhere.
DepthStageMemory EstimateDepthStageMemory(const Workspace& workspace,
                                          const PatchMatchOptions& options,
                                          const DepthStageOptions& stage,
                                          const DeviceMemoryBudget& budget = {});

// Throws Error when `memory` exceeds stage.DeviceMemoryLimit(device) or one buffer exceeds the
// device's largest allocation. The one-line message names the view, the sizes, the knobs
// (--max_image_size, --max_src_images, --max_device_memory) and the largest --max_image_size
// and --max_src_images that would fit. RunDepthStage calls it before allocating anything.
void CheckDepthStageMemory(const DepthStageMemory& memory, const Workspace& workspace,
                           const PatchMatchOptions& options, const DepthStageOptions& stage,
                           const DeviceInfo& device);

// Throws Error when the depth stage's host memory (memory.host_bytes, plus the largest pass's
// device buffers on a CPU device, whose buffers are host memory) exceeds AvailableHostBytes
// (sdmvs/util/process_memory.h): such a run would be killed half way by the kernel's
// out-of-memory killer. The message names the --max_image_size that fits about. RunDepthStage
// calls it before any work.
void CheckDepthStageHostMemory(const DepthStageMemory& memory, const Workspace& workspace,
                               const DeviceInfo& device);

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
  double evaluations = 0;  // hypothesis x source cost evaluations that sample (see PatchMatchOutput); 0 when skipped
};

// A view pass whose outputs existed but whose digest record differs from this run's: it is
// computed again.
struct StalePass {
  std::string view;    // image name
  int pass = 0;
  std::string why;     // the first difference, e.g. "PatchMatch.window_radius 5 -> 3"
};

struct DepthStageReport {
  std::string device;                 // DeviceInfo::Describe() (of this rank)
  int views_computed = 0;
  int views_skipped = 0;              // resumed: outputs already valid
  double seconds = 0;                 // wall time of the whole stage
  std::vector<double> view_seconds;   // per computed view and pass, in order
  double evaluations = 0;             // hypothesis x source cost evaluations that sample (all passes)
  double samples = 0;                 // their window sample lanes (PatchMatchOutput::samples)
  uint64_t peak_device_bytes = 0;    // counted by the allocator over all passes
  DepthStageMemory memory;            // the estimate checked before the first pass
  std::vector<PassWeights> weights;   // per computed view pass, in order
  std::map<std::string, KernelStats> kernels;  // device time per kernel, all computed passes
  // The fields below, like the per-view ones above, cover every rank on rank 0 of an MPI job
  // and are empty on the other ranks; "in order" means by pass, then view.
  std::vector<ViewPassRecord> computed;  // in order
  std::vector<ViewPassRecord> skipped;   // resumed (outputs valid, digest records match), in order
  std::vector<StalePass> stale;          // outputs found but made from other inputs or options
  int ranks = 1;                         // processes of the job
  std::vector<std::string> rank_devices;  // per rank: "<host>: <device>"
  std::string deformed_offset;  // the deformed cost patch's offset rule used (auto resolved), or ""
  int photometric_scale = 1;    // the photometric pass's image side divisor used (auto resolved)
};

// True for --device reference (one entry of a device list, see DeviceSpecForRank).
bool IsReferenceDevice(const std::string& spec);
// The device one entry `spec` names: SelectDevice(spec), or for reference the host as the
// memory checks see it (name "reference", global memory = the host's physical memory).
DeviceInfo SelectDepthDevice(const std::string& spec);
// The banner line of the depth stage's device: DeviceInfo::Describe() of the OpenCL device
// `spec` selects, or the reference's description.
std::string DescribeDepthDevice(const std::string& spec);
// Working images of at least this many pixels (the largest view's) get coarse to fine from
// --PatchMatch.photometric_scale auto: 1 megapixel, between the 640x480 temple (where the
// coarse pass costs 4 % of the points inside its box) and the 1280x1024 walnut (where it
// raises F1 at 1 and 2 mm and takes ~0.7x the time; README "Coarse to fine").
inline constexpr int64_t kCoarseToFineMinPixels = 1000000;
// `options` with --PatchMatch.photometric_scale auto resolved for the whole model (every
// shard and rank of a run gets the same schedule): "2" when the largest working image has at
// least kCoarseToFineMinPixels pixels and num_geom_passes >= 2, else "1". Other values stay.
PatchMatchOptions ResolvePhotometricScale(const Model& model, PatchMatchOptions options);
// `options` with --PatchMatch.deformed_offset auto resolved for this workspace: "paper" when
// the instance masks come from files (ResolveSegmentationMethod gives sam), else "minimal".
PatchMatchOptions ResolveDeformedOffset(const Workspace& workspace, PatchMatchOptions options,
                                        const SegmentationOptions& segmentation);

DepthStageReport RunDepthStage(const Workspace& workspace, const PatchMatchOptions& options,
                               const DepthStageOptions& stage);
// The same on every rank of `cluster` (sdmvs/dist/cluster.h): rank 0 plans each pass (which
// view passes are done), the views are handed out one at a time, and a pass ends when all of
// its views are written. Every rank must call it with the same arguments.
DepthStageReport RunDepthStage(const Workspace& workspace, const PatchMatchOptions& options,
                               const DepthStageOptions& stage, Cluster& cluster);

}  // namespace sdmvs
