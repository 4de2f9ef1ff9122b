// Scalar C++ twins of kernels/filter.cl (DESIGN §3.10): the checkerboard median filter of one
// pixel (its depth replaced by the median of its own and up to 20 other-colour neighbours'
// depths, normal kept; skipped below min_cost) and the export of one pixel's depth and normal.
#pragma once

#include "mvs/reference/geometry_reference.h"

namespace sdmvs::reference {

constexpr int kFilterMaxValues = 21;  // filter.cl FILTER_MAX_VALUES

// planes: 4 floats per pixel; updates pixel (x, y) in place.
void MedianFilterPixel(const Intrinsics& K, int width, int height, float* planes, const float* costs,
                       float min_cost, int x, int y);

// Depth (camera z) of the plane at pixel (x, y)'s centre.
float ExportDepth(const Intrinsics& K, const Vec4& plane, int x, int y);

}  // namespace sdmvs::reference
