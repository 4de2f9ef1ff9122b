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
#include "sdmvs/mvs/patch_match_options.h"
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
};

struct KernelStats {
  int64_t launches = 0;
  double seconds = 0.0;  // device time from OpenCL profiling events
};

struct PatchMatchOutput {
  DenseMap depth;      // 1 channel, unthresholded plane depth
  DenseMap normal;     // 3 channels, camera frame
  DenseMap cost;       // 1 channel, aggregated cost
  double evaluations = 0;  // hypothesis x source cost evaluations
  double seconds = 0;
  uint64_t device_bytes = 0;  // bytes this pass allocated on the device
  std::array<float, 3> weights = {0, 0, 0};  // (w_ms, w_rp, w_pc) this pass ran with
  std::string em_log;         // the M-step's log line, "" when it did not run
  std::map<std::string, KernelStats> kernels;  // per kernel name, this pass
};

// Floating-point operations of one hypothesis x source evaluation of the matching cost
// (the `evaluations` counted by the kernels), for the benchmarks' GFLOP/s: per pyramid level,
// NUM_SAMPLES rounded up to 8 lanes x 40 flop (homography 15 incl. the divide, bilinear
// sample 14, NCC sums 7, level scaling 4) plus ~90 for the homography and the NCC itself.
double CostFlopsPerEvaluation(const PatchMatchOptions& options);

class PatchMatch {
 public:
  PatchMatch(const DeviceInfo& device, const PatchMatchOptions& options);
  ~PatchMatch();
  PatchMatch(const PatchMatch&) = delete;
  PatchMatch& operator=(const PatchMatch&) = delete;

  PatchMatchOutput Run(const PatchMatchInput& input);

  // Device bytes one pass needs for a reference of width x height with num_sources sources
  // of the same size (image pyramids, hypotheses, costs, winners, labels and boundary
  // distances, source depths, outputs).
  static uint64_t EstimateDeviceBytes(int width, int height, int num_sources,
                                      const PatchMatchOptions& options);
  const DeviceInfo& device() const;
  uint64_t peak_device_bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sdmvs
