// PatchMatch: one OpenCL PatchMatch pass for one reference view (DESIGN §3, ACMMP class). The
// host class hides every OpenCL object; callers hand in images, cameras and (for geometric
// passes) the sources' depth maps, and get depth, normal and cost maps back.
#pragma once
#include <array>
#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <map>
#include <memory>
#include <vector>

#include "sdmvs/cl/devices.h"
#include "sdmvs/core/camera.h"
#include "sdmvs/core/dense_map.h"
#include "sdmvs/mvs/depth/patch_match_options.h"
#include "sdmvs/seg/instance_masks.h"

namespace sdmvs {

struct PatchMatchView {
  Camera camera;               // at the image's resolution
  const float* gray = nullptr;  // camera.width * camera.height, 0..255
  const DenseMap* depth = nullptr;  // geometric passes: the view's latest depth (channel 0)
};

struct PatchMatchInput {
  uint32_t view_id = 0;          // key of the RNG streams (the view's index in the model)
  PatchMatchView ref;
  std::vector<PatchMatchView> sources;
  double depth_min = 0;          // scene units
  double depth_max = 0;
  bool geometric = false;        // add the reprojection term (sources' depth needed)
  int pass = 0;                  // 0 photometric, 1.. geometric: keys the RNG streams
  const DenseMap* init = nullptr;  // previous pass of ref: 5 channels depth, nx, ny, nz, cost
  // Instance labels of ref at its resolution; needed by --PatchMatch.cost_patch deformed and
  // --PatchMatch.propagation deformed (nullptr: one instance, i.e. square patches).
  const LabelMap* labels = nullptr;
  // (w_ms, w_rp, w_pc) of this pass, e.g. from the EM M-step; negative = the options' values.
  std::array<float, 3> weights = {-1.0f, -1.0f, -1.0f};
  // EM (--PatchMatch.em on): the reliable reference pixels of the M-step. In a pass that
  // starts from `init`, the M-step runs on the init hypotheses first (they are the previous
  // pass's E-step result) and this pass then runs with the weights it chose.
  const std::vector<Eigen::Vector2i>* em_pixels = nullptr;
  // --PatchMatch.planar_prior: the reference's plane prior, 4 channels (depth, nx, ny, nz) at
  // its resolution, depth 0 = no prior at that pixel (BuildPlanarPrior). nullptr: none.
  const DenseMap* prior = nullptr;
};

struct KernelStats {
  int64_t launches = 0;
  double seconds = 0.0;  // device time from OpenCL profiling events
};

struct PatchMatchOutput {
  DenseMap depth;      // 1 channel, unthresholded plane depth
  DenseMap normal;     // 3 channels, camera frame
  DenseMap cost;       // 1 channel, aggregated cost
  // hypothesis x source cost evaluations, counting only pixels whose reference window is not
  // flat at every level (a flat one costs COST_MAX without sampling, cost.cl RefPatch::matchable)
  double evaluations = 0;
  // hypothesis x source x window-sample evaluations: each evaluation counted with the sample
  // lanes its pixel's window computes (RefPatch lanes: the levels that are sampled, flat ones
  // not, each level's samples rounded up to the lanes BilateralNccCost runs)
  double samples = 0;
  double seconds = 0;
  uint64_t device_bytes = 0;  // bytes this pass allocated on the device (counted by the allocator)
  std::array<float, 3> weights = {0, 0, 0};  // (w_ms, w_rp, w_pc) this pass ran with
  std::string em_log;         // the M-step's log line, "" when it did not run
  std::map<std::string, KernelStats> kernels;  // per kernel name, this pass
};

// Floating-point operations per sample lane of the matching cost (PatchMatchOutput::samples),
// for the benchmarks' GFLOP/s: 40 per lane (homography 15 incl. the divide, bilinear sample 14,
// NCC sums 7, level scaling 4) plus the ~90 of one level's homography and NCC spread over the
// square window's lanes (36 for 11 x 11 every 2 pixels).
double CostFlopsPerSample(const PatchMatchOptions& options);

// The device memory one pass may take: the depth stage's --max_device_memory (or the device's
// global memory) and the device's largest single allocation.
struct DeviceMemoryBudget {
  uint64_t total = UINT64_MAX;           // bytes, all buffers of one pass
  uint64_t largest_buffer = UINT64_MAX;  // bytes, one buffer
};

// What decides the device memory of one PatchMatch pass.
struct PatchMatchPassShape {
  int width = 0;                           // reference, pixels
  int height = 0;
  std::vector<std::array<int, 2>> sources;  // (width, height) of each source, pixels
  bool geometric = false;                  // the sources' depth maps are uploaded
  bool use_init = false;                   // the reference's previous-pass maps are uploaded
  bool em_step = false;                    // the M-step's cost-term buffer
  // The M-step keeps every source's C_ms of the init hypotheses (PatchMatchBuffers::
  // source_costs), so they are scored once; without it they are scored three times (Init,
  // CostTerms, Init under the new weights), with the same maps (RunPatchMatchSchedule).
  bool keep_source_costs = false;

  // The pass `pass` (0 photometric) of a reference with these sources under `options`; with
  // an M-step it keeps the source costs unless that takes the pass over `budget`
  // (FitToBudget).
  static PatchMatchPassShape For(int width, int height, const std::vector<std::array<int, 2>>& sources,
                                 int pass, const PatchMatchOptions& options,
                                 const DeviceMemoryBudget& budget = {});
  // Drops keep_source_costs when the pass's buffers with them exceed `budget`: such a pass
  // scores its init hypotheses twice more rather than not running at all.
  void FitToBudget(const PatchMatchOptions& options, const DeviceMemoryBudget& budget);
};

// Bytes of every device buffer one pass allocates. PatchMatch::Run takes its allocation sizes
// from here (and checks them against its host arrays), so the memory estimate that the depth
// stage makes before any work can never drift from what is really allocated.
struct PatchMatchBuffers {
  uint64_t images = 0;       // image pyramids of reference and sources, every level
  uint64_t params = 0;       // per-source camera parameters
  uint64_t info = 0;         // view table
  uint64_t depths = 0;       // sources' depth maps (geometric passes)
  uint64_t planes = 0;       // plane hypotheses
  uint64_t costs = 0;
  uint64_t selected = 0;     // selected-view bit masks
  uint64_t evals = 0;        // evaluation counters
  uint64_t sample_lanes = 0; // window sample lanes per evaluation, per pixel (InitHypotheses)
  uint64_t winners = 0;      // propagation-domain winners
  uint64_t labels = 0;       // instance labels, every level the kernels read
  uint64_t boundaries = 0;   // boundary distances, same levels
  uint64_t init_depth = 0;   // previous pass of the reference
  uint64_t init_normal = 0;
  uint64_t out_depth = 0;
  uint64_t out_normal = 0;
  uint64_t out_cost = 0;
  uint64_t terms = 0;        // EM M-step cost terms (0 = not allocated)
  uint64_t source_costs = 0; // every source's C_ms of the init hypotheses (M-step passes)
  uint64_t prior = 0;        // planar prior, one float4 per pixel (--PatchMatch.planar_prior)

  static PatchMatchBuffers For(const PatchMatchPassShape& shape, const PatchMatchOptions& options);
  uint64_t Total() const;
  uint64_t Largest() const;  // the largest single buffer (vs CL_DEVICE_MAX_MEM_ALLOC_SIZE)
  // "images 1.2 MiB, hypotheses 0.3 MiB, ..." grouped the way a user thinks of them.
  std::string Describe() const;
};

class PatchMatch {
 public:
  // `budget`: what one pass may allocate; an M-step pass whose kept source costs would not fit
  // it scores its init hypotheses three times instead (PatchMatchPassShape::FitToBudget).
  PatchMatch(const DeviceInfo& device, const PatchMatchOptions& options,
             const DeviceMemoryBudget& budget = {});
  ~PatchMatch();
  PatchMatch(const PatchMatch&) = delete;
  PatchMatch& operator=(const PatchMatch&) = delete;

  PatchMatchOutput Run(const PatchMatchInput& input);

  // Device bytes the larger of a photometric and a geometric pass needs for a reference of
  // width x height with num_sources sources of the same size: PatchMatchBuffers::For(...).Total().
  static uint64_t EstimateDeviceBytes(int width, int height, int num_sources,
                                      const PatchMatchOptions& options);
  const DeviceInfo& device() const;
  uint64_t peak_device_bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sdmvs
