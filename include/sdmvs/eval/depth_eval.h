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
};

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
