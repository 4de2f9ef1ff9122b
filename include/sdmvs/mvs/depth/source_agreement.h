// How many sources confirm each pixel of a reference depth map: the multi-view check the
// depth stage applies to its geometric maps (PatchMatchOptions::rescue_min_agreeing). Source j
// agrees with pixel p of depth d when p's point at d projects into j's map onto a pixel whose
// depth, projected back, lands within max_reproj_error pixels of p's centre at a camera depth
// within max_depth_diff (relative) of d: fusion's reprojection and depth tests
// (fusion_rule::DepthAgrees, the same code), without its normal test. COLMAP's geometric
// filter (filter_min_num_consistent) counts the same way.
#pragma once
#include <cstdint>
#include <vector>

#include "sdmvs/core/camera.h"
#include "sdmvs/core/dense_map.h"
#include "sdmvs/mvs/depth/patch_match.h"

namespace sdmvs {

// Per pixel of `depth` (channel 0, at ref_camera's size; <= 0 = none), the number of
// `sources` (each with its camera and a depth map at that camera's size; a source without a
// map counts for no pixel) that agree, at most 255. Throws Error when a map does not match
// its camera's size.
std::vector<uint8_t> CountAgreeingSources(const DenseMap& depth, const Camera& ref_camera,
                                          const std::vector<PatchMatchView>& sources,
                                          double max_reproj_error, double max_depth_diff);

}  // namespace sdmvs
