// PatchMatchOptions: every knob of the per-view depth estimation (DESIGN §3), mirrored 1:1 by
// the CLI as --PatchMatch.<field>. Named values are strings checked against their lists.
#pragma once
#include <cstdint>
#include <string>

namespace sdmvs {

struct PatchMatchOptions {
  // Matching cost (§3.3).
  int window_radius = 5;             // pixels: patch side L = 2 * radius + 1
  int window_step = 2;               // pixels between samples (every other row and column)
  float sigma_spatial = 5.0f;        // pixels, bilateral spatial scale
  float sigma_color = 3.0f;          // gray levels (0..255), bilateral colour scale
  std::string cost_patch = "square";  // square
  float min_texture = 0.0f;          // gray levels: weighted std of the reference window below
                                     // which a pixel is not matched (0 = only exactly flat)
  // Schedule (§3.8): random init, photometric pass, then geometric passes.
  int num_iterations = 3;            // red+black sweeps of the photometric pass
  int num_geom_passes = 2;           // geometric passes after the photometric one
  int num_geom_iterations = 2;       // sweeps per geometric pass
  float geom_consistency_weight = 0.2f;  // lambda on the reprojection term (§3.10)
  float geom_max_cost = 3.0f;        // pixels, cap of the reprojection term
  // View selection (§3.4).
  int num_view_samples = 15;         // Monte-Carlo draws of view weights per pixel
  // Propagation (§3.6) and refinement (§3.10).
  std::string propagation = "acmmp";  // acmmp
  int prop_scales = 1;               // pyramid levels the domains gather candidates from, 1..3
  std::string domain_search = "balanced";  // balanced (work-group reduction) | serial
  std::string refine = "acmmp";       // acmmp | none
  // Median filter after each pass (§3.10).
  bool filter = true;                // checkerboard median filter after every pass
  float filter_min_cost = 0.001f;    // NCC cost below which a pixel is left unfiltered
  // Output.
  float max_output_cost = 1.2f;      // aggregated cost above which the depth is written as 0
  uint64_t seed = 0;                 // RNG key: same seed => identical maps on one device

  void Check() const;   // throws Error("--PatchMatch.<field> ...") for an invalid value
  void Print() const;
};

}  // namespace sdmvs
