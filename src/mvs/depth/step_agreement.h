// Per-kernel agreement of two PatchMatch step implementations (e.g. an OpenCL device and the
// C++ reference, or two OpenCL devices): each step runs on both from one shared input state
// (the first implementation's state, copied into the second), and their outputs are compared
// pixel by pixel. Because both start every step from the same bytes, a difference is the
// step's own: float rounding (a different winner where two candidates' costs are within a few
// ulps) or a real mismatch between the two (which shows as a low share).
#pragma once
#include <string>
#include <vector>

#include "mvs/depth/patch_match_steps.h"

namespace sdmvs {

struct StepTolerances {
  double depth = 1e-4;   // relative depth of the plane at the pixel centre
  double normal = 1e-4;  // per normal component
  double cost = 1e-4;    // absolute (costs lie in 0..2)
};

struct StepAgreement {
  // init | cost_terms | init_terms | rescore | domain_argmin | update | filter | export
  std::string step;
  size_t pixels = 0;          // pixels the step wrote
  size_t same = 0;            // same result: planes (or winners, or depths) within tolerance
  size_t cost_within = 0;     // of `same`: cost (or every cost term) within tolerance
  size_t same_selected = 0;   // selected-view bits identical (init, update)
  double max_cost_diff = 0;   // over `same`
  double max_depth_diff = 0;  // relative, over `same`

  double SameShare() const { return pixels ? static_cast<double>(same) / pixels : 1.0; }
  double CostWithinShare() const { return same ? static_cast<double>(cost_within) / same : 1.0; }
  double SelectedShare() const { return pixels ? static_cast<double>(same_selected) / pixels : 1.0; }
};

// Runs init, cost terms, init keeping terms and rescore (those three when the problem computes
// C_pc), `warmup_sweeps` red/black sweeps on
// `a` alone (so the compared steps see converging hypotheses, where near-ties are common), then
// domain argmin, update, median filter and export of both colours, each from a's state.
// Leaves both implementations in an unspecified state.
std::vector<StepAgreement> CompareSteps(PatchMatchSteps& a, PatchMatchSteps& b,
                                        const PackedProblem& problem, int warmup_sweeps,
                                        const StepTolerances& tolerances = {});

}  // namespace sdmvs
