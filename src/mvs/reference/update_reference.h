// Scalar C++ twin of kernels/propagate.cl CheckerboardUpdate (DESIGN §3.4, §3.6, §3.10): for one
// pixel, the 8 domain winners scored against every source, the view weights drawn from the
// pixel's purpose-1 stream with the neighbours' prior, the cheapest in-range candidate taken if
// it beats the current plane, then the refinement with the same weights (purpose-2 stream).
#pragma once
#include <cstdint>
#include <vector>

#include "mvs/reference/problem_reference.h"
#include "mvs/reference/refine_reference.h"

namespace sdmvs::reference {

// Hypotheses of every pixel, the layout of the kernels' buffers.
struct HypothesisBuffers {
  std::vector<float> planes;          // 4 per pixel
  std::vector<float> costs;
  std::vector<uint32_t> selected;
  std::vector<uint32_t> evaluations;
  std::vector<int> winners;           // 8 per pixel
};

struct UpdateSettings {
  int num_view_samples = 15;          // NUM_VIEW_SAMPLES
  Refinement refinement = Refinement::kAcmmp;
  uint32_t seed_lo = 0, seed_hi = 0, view_id = 0;
  // Score a plane once when several winners (or the pixel itself) carry its bits, as the kernel
  // does; false scores every candidate, which tests use to prove the reuse changes no bit.
  bool reuse_equal_planes = true;
  // Leave a source unscored by the remaining candidates once kRuledOutBadMatches of them cost
  // more than kBadMatchCost against it (its weight is then 0), as the kernel does; false
  // scores every pair, which tests use to prove the skip changes no bit.
  bool skip_ruled_out_sources = true;
  // SKIP_UNMATCHED (PatchMatchOptions::SkipsUnmatchedPixels): a pixel whose window is flat at
  // every level is left as it is. It is known by its evaluation counter, still 0 after the
  // init (which counts NUM_SOURCES at every matched pixel), as in the kernel.
  bool skip_unmatched = false;
};

// The settings the kernel gets for a problem of `view_id` (num_view_samples, refinement, seed).
UpdateSettings MakeUpdateSettings(const PatchMatchOptions& options, uint32_t view_id);

// Updates pixel (x, y) in place; reads only other-colour pixels besides itself, like the kernel.
void CheckerboardUpdatePixel(const ProblemView& pb, const UpdateSettings& settings, int x, int y,
                             int iteration, uint32_t rng_iteration, HypothesisBuffers* h);

}  // namespace sdmvs::reference
