// Scalar C++ twins of kernels/cost.cl: the reference half of the bilateral NCC window, the
// bilateral NCC cost of one plane against one source, and the geometric (reprojection) cost.
#pragma once
#include <vector>

#include "mvs/reference/geometry_reference.h"

namespace sdmvs::reference {

constexpr float kCostMax = 2.0f;

struct WindowParams {
  int radius = 5;            // pixels
  int step = 2;              // pixels
  float sigma_spatial = 5;   // pixels
  float sigma_color = 3;     // gray levels
  float min_ref_variance = 1e-5f;  // gray levels squared
  int SamplesPerAxis() const { return (2 * radius) / step + 1; }
};

struct RefPatch {
  std::vector<float> value;   // I_r(sample) - I_r(centre), row by row
  std::vector<float> weight;  // normalised bilateral weights
  float mean = 0;
  float var = 0;
};

RefPatch BuildRefPatch(const float* image, int width, int height, int x, int y,
                       const WindowParams& window);
float BilateralNccCost(const RefPatch& patch, const WindowParams& window, int x, int y,
                       const Mat3& h, const float* src, int src_width, int src_height);
float GeometricCost(const Intrinsics& Kr, int x, int y, const Vec4& plane,
                    const float* source_params, const float* src_depth, int src_width,
                    int src_height, float max_cost);

}  // namespace sdmvs::reference
