// How much sky a fused cloud holds. An outdoor capture sees sky, where multi-view stereo has
// nothing to match, and a speckle of points survives fusion there and along roof lines (the
// sky next to a roof takes the roof's depth). Two measures:
//  * colour and range (real scenes, no ground truth): points whose colour is sky-like (bright
//    bluish white or blue) and that lie beyond the far end of their reference view's
//    sparse points' depths, where SfM found no structure;
//  * ground truth (synthetic scenes with gt/<name>.depth.bin): points whose reference pixel
//    sees no surface (GT depth 0).
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sdmvs/io/ply.h"
#include "sdmvs/io/workspace.h"

namespace sdmvs {

struct SkyShareOptions {
  // A sky-like colour (IsSkyColour, sdmvs/mvs/fusion/sky_mask.h).
  double min_value = 0.88;        // HSV value, the brightest channel / 255
  double max_saturation = 0.35;   // HSV saturation
  double far_percentile = 99;     // percent of a view's sparse depths: its "far end"

  void Check() const;  // throws Error naming the field
};

struct SkyShare {
  size_t points = 0;                  // points measured (those with a reference view)
  size_t sky_coloured = 0;            // colour sky-like
  size_t beyond_sparse = 0;           // farther than the reference view's sparse far end
  size_t sky_coloured_beyond = 0;     // both: the colour-and-range measure
  int64_t gt_sky = -1;                // reference pixel sees no GT surface; -1 without GT
  int64_t gt_surface = -1;            // reference pixel sees a GT surface; -1 without GT

  double Share(size_t count) const { return points ? static_cast<double>(count) / points : 0.0; }
  std::string Describe() const;       // one line
};

// Per view, the `percentile` of the camera depths of the sparse points it observes (0 for a
// view without points).
std::vector<double> SparseFarDepths(const Model& model, double percentile);

// Measures `cloud` (fused.ply with its visibility: image indices in the model file's order,
// the first one the reference view). gt_dir "" = no GT measure; else gt_dir/<name>.depth.bin
// per view (missing files: views without GT are not counted in gt_*).
SkyShare MeasureSkyShare(const Workspace& workspace, const PointCloud& cloud,
                         const std::string& gt_dir, const SkyShareOptions& options = SkyShareOptions());

}  // namespace sdmvs
