// Depth-map error against ground-truth depth maps (0 = unknown in both). When the map and the
// GT differ in size (a reduced --max_image_size), each estimated pixel is compared with the GT
// pixel under its centre.
#pragma once
#include <string>
#include <vector>

#include "sdmvs/core/dense_map.h"

namespace sdmvs {

struct DepthEvalResult {
  std::string name;              // view name, or "all" for the pooled result
  size_t gt_valid = 0;           // pixels with GT depth
  size_t estimated = 0;          // of those, pixels with an estimated depth
  double valid_share = 0;        // estimated / gt_valid
  // Shares of the GT-valid pixels whose estimate is within 1 % / 2 % of the GT depth
  // (a missing estimate counts as a miss), and the same among estimated pixels only.
  double within_1pct = 0;
  double within_2pct = 0;
  double within_1pct_of_estimated = 0;
  double within_2pct_of_estimated = 0;
  double mean_abs_error = 0;     // scene units, over estimated pixels
  double mean_rel_error = 0;     // |d - gt| / gt, over estimated pixels
  double median_rel_error = 0;   // over estimated pixels
  // When the GT is quantized on a disparity lattice (every GT depth is K / D for one constant
  // K and integer D, as structured-light GT stored as integer disparities is), K and the share
  // of GT-valid pixels whose estimate is within one GT step, |K / d - K / d_gt| <= 1 (a missing
  // estimate counts as a miss), and the median signed step error K / d - K / d_gt over the
  // estimated pixels. disparity_scale = 0 when the GT is not on such a lattice (fields unset).
  double disparity_scale = 0;
  double within_one_step = 0;
  double median_step_error = 0;
};

// K of a depth map on a disparity lattice (every valid depth K / D, D a positive integer): the
// 1 / depth values of such a map are multiples of 1 / K, so K is the inverse of the smallest
// gap between its distinct 1 / depth values, confirmed on every pixel (K / depth within 0.01
// of an integer). 0 when the map is not on a lattice or has fewer than 2 distinct depths.
double DisparityLatticeScale(const DenseMap& gt);

// Throws Error when either map is not single-channel or the aspect ratios differ by > 1 %.
DepthEvalResult EvaluateDepthMap(const DenseMap& depth, const DenseMap& gt);

// For every GT map <workspace>/gt/<image name>.depth.bin with an estimated
// <output_root>/stereo/depth_maps/<image name>.<kind>.bin (output_root "" = workspace),
// evaluates it; the last entry pools all pixels ("all"). GT maps without an estimate are
// skipped (and named on stdout). Throws Error when no view has both.
std::vector<DepthEvalResult> EvaluateDepthMaps(const std::string& workspace,
                                               const std::string& kind,
                                               const std::string& output_root = "");

void PrintDepthEval(const std::vector<DepthEvalResult>& results);     // a table on stdout
std::string DepthEvalToJson(const std::vector<DepthEvalResult>& results);

}  // namespace sdmvs
