// PatchMatchSteps: the kernels of one PatchMatch pass as separate steps (init, cost terms,
// domain argmin, checkerboard update, median filter, export) over a hypothesis state that
// can be read and overwritten. Two implementations run the same packed problem
// (problem_packing.h): the OpenCL kernels (patch_match_kernels.h) and the scalar C++
// reference (reference/patch_match_reference.h). RunPatchMatchSchedule drives either through
// the pass schedule of DESIGN §3.8/§3.10, so PatchMatch::Run and the reference differ only in
// where each step executes; the cross-device suite (tests/xdev, bench/cross_device) also
// runs single steps of two implementations from one state and compares their outputs.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mvs/depth/problem_packing.h"
#include "sdmvs/mvs/depth/patch_match.h"

namespace sdmvs {

// Per-pixel hypotheses between steps (N = width * height pixels).
struct HypothesisState {
  std::vector<float> planes;        // 4 N: (n.x, n.y, n.z, d) per pixel, reference frame
  std::vector<float> costs;         // N: aggregated cost
  std::vector<uint32_t> selected;   // N: bit j = source j selected
  std::vector<uint32_t> evaluations;  // N: hypothesis x source cost evaluations so far
};

class PatchMatchSteps {
 public:
  virtual ~PatchMatchSteps() = default;
  virtual std::string Name() const = 0;  // "reference" or the OpenCL device's id and name

  // (w_ms, w_rp, w_pc) of the following steps.
  virtual void SetWeights(float w_ms, float w_rp, float w_pc) = 0;
  // kernels/init.cl InitHypotheses on every pixel.
  virtual void Init() = 0;
  // kernels/terms.cl ExportCostTerms: 3 planes of N (C_ms, C_rp, C_pc per pixel).
  virtual std::vector<float> CostTerms() = 0;
  // kernels/init.cl InitHypotheses with keep_terms: Init, keeping every source's C_ms of the
  // new hypotheses; returns what CostTerms() would return for the new state.
  virtual std::vector<float> InitKeepingTerms() = 0;
  // kernels/init.cl RescoreHypotheses: the costs and selected views the last InitKeepingTerms
  // would have given under the current weights (SetWeights), from the C_ms it kept (C_rp and
  // C_pc computed again), so the same state as Init() with these weights; no NCC is computed
  // and no evaluation counted.
  virtual void Rescore() = 0;
  // kernels/domains.cl DomainArgmin: the 8 domain winners of every pixel of `color`.
  virtual void DomainArgmin(int color) = 0;
  // kernels/propagate.cl CheckerboardUpdate of `color` at sweep `iteration` of the pass.
  virtual void Update(int color, int iteration) = 0;
  // kernels/filter.cl CheckerboardMedianFilter of `color`.
  virtual void Filter(int color) = 0;
  // kernels/filter.cl ExportMaps: depth, normal and cost maps and the evaluation count.
  virtual void Export(PatchMatchOutput* out) = 0;

  virtual HypothesisState ReadState() = 0;
  virtual void WriteState(const HypothesisState& state) = 0;
  virtual std::vector<int> ReadWinners() = 0;  // 8 N, as DomainArgmin left them
  virtual void WriteWinners(const std::vector<int>& winners) = 0;
  // N, the sample lanes one evaluation of each pixel computes, as the last Init wrote them
  // (init.cl sample_lanes; Export's `samples` is the sum of evaluations x lanes).
  virtual std::vector<uint16_t> ReadSampleLanes() = 0;
};

// The pass: init with the problem's weights; with an M-step, the cost terms of the init
// hypotheses at `em_pixels` (InitKeepingTerms), SolveWeights, and the init hypotheses rescored
// under the weights it chose (Rescore: what a second Init would give; without
// problem.keep_source_costs, Init + CostTerms, then Init again: the same state); then
// red/black sweeps (domain argmin, update; num_iterations in pass 0, num_geom_iterations in the
// later ones), the median filter when enabled, and the export. Fills out->depth, normal, cost,
// evaluations, weights and em_log. `observer` (benchmarks: bench_sweeps) is called right
// before (done = false) and right after (done = true) every Update, with its sweep and colour.
using SweepObserver = std::function<void(int iteration, int color, bool done)>;
void RunPatchMatchSchedule(PatchMatchSteps& steps, const PackedProblem& problem,
                           const PatchMatchOptions& options,
                           const std::vector<Eigen::Vector2i>* em_pixels, PatchMatchOutput* out,
                           const SweepObserver& observer = nullptr);

}  // namespace sdmvs
