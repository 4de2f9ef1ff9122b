// Coarse-to-fine schedule (--PatchMatch.photometric_scale, ACMMP's multi-scale idea): the
// photometric pass runs on images 1/scale the size, and the first geometric pass starts from
// its planes carried to the working resolution. Its sources' depth maps are carried the same
// way, so the reprojection term compares like with like.
#pragma once

#include "sdmvs/core/camera.h"
#include "sdmvs/core/dense_map.h"

namespace sdmvs {

// Carries plane maps (channel 0 depth in the camera frame along the optical axis, channels
// 1..3 the camera-frame normal, further channels copied, e.g. the cost) from `coarse_camera`'s
// size to `fine_camera`'s. The two cameras must be the same camera at two sizes
// (Camera::Resized). Each fine pixel takes the plane of the coarse pixel its centre falls in
// (nearest, like ResampleLabels) and the depth of that plane along its own ray, so a plane stays
// a plane instead of becoming a staircase of fronto-parallel tiles. Where the plane is seen
// edge-on from the fine ray, or its depth there would leave [depth / 2, 2 depth] of the coarse
// pixel's depth, the coarse depth is kept. A depth <= 0 (no hypothesis) stays as it is.
DenseMap UpsamplePlaneMaps(const DenseMap& coarse, const Camera& coarse_camera, const Camera& fine_camera);

}  // namespace sdmvs
