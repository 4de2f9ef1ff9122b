// Scalar C++ twins of kernels/cost.cl: the reference half of the bilateral NCC window at every
// pyramid level (square or deformed by the boundary distances), the multi-scale bilateral NCC
// cost C_ms of one plane against one source (its source half in the kernel's 8 lanes and
// reduction order), and the geometric (reprojection) cost.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "mvs/depth/pyramid.h"
#include "mvs/reference/geometry_reference.h"

namespace sdmvs::reference {

constexpr float kCostMax = 2.0f;

struct WindowParams {
  int radius = 5;            // pixels
  int step = 2;              // pixels
  float sigma_spatial = 5;   // pixels
  float sigma_color = 3;     // gray levels
  float min_ref_variance = 1e-5f;  // gray levels squared
  int scales = 1;            // COST_SCALES
  bool deformed = false;     // COST_PATCH_DEFORMED
  float min_side = 11.0f;    // pixels, DEFORMED_MIN_SIDE
  bool paper_offset = false;  // DEFORMED_OFFSET_PAPER: the paper's centre offset, else the minimal shift
  bool only_crossing = false;  // DEFORM_ONLY_CROSSING: deform only windows that cross the instance boundary
  // gray levels squared, MULTISCALE_MAX_VARIANCE (0 = off): a level-0 window at least this
  // varied is matched at level 0 alone (BuildRefPatch then returns one level)
  float multiscale_max_variance = 0.0f;
  int SamplesPerAxis() const { return (2 * radius) / step + 1; }
};

struct RefPatchLevel {
  std::vector<float> ox, oy;  // sample offsets from the pixel, level pixels
  std::vector<float> value;   // I_r(sample) - I_r(pixel)
  std::vector<float> weight;  // normalised bilateral weights
  float mean = 0;
  float var = 0;
};
using RefPatch = std::vector<RefPatchLevel>;  // one entry per level used at the pixel

// The sides (L_h, L_v) of a patch of side L deformed by the boundary distances b (d_l, d_r,
// d_u, d_d; their sum > 0), each clipped to [min_side, 4L] (DeformedSides in common.cl: the
// rule of the cost window and of the propagation patch).
std::array<float, 2> DeformedSides(const std::array<uint8_t, 4>& b, float L, float min_side);

// Centre offset along one axis (MinimalPatchShift in cost.cl): the smallest shift that keeps
// a patch reaching `reach` pixels either side inside an instance extending `neg` pixels before
// and `pos` after the pixel; the instance's midpoint when it is narrower; within +-reach.
float MinimalPatchShift(float neg, float pos, float reach);

// Offsets and spatial distances of one level's window for boundary distances b.
void WindowLayout(const std::array<uint8_t, 4>& b, const WindowParams& window,
                  std::vector<float>* ox, std::vector<float>* oy, std::vector<float>* dist);

// boundaries[l]: the reference's boundary distances at level l (only read when deformed).
RefPatch BuildRefPatch(const Pyramid& ref, const std::vector<std::vector<std::array<uint8_t, 4>>>& boundaries,
                       int x, int y, const WindowParams& window);
// False when every level's window is flatter than min_ref_variance (cost.cl RefPatch::matchable):
// every cost is then kCostMax, nothing is sampled and no evaluation is counted.
bool Matchable(const RefPatch& patch, float min_ref_variance);
// Sample lanes one hypothesis x source evaluation of the kernel computes (cost.cl RefPatch::lanes):
// per level that is not flat, its sample count rounded up to the lanes BilateralNccCost runs
// (chunks of 8, a last chunk of at most 4 as 4 lanes); 0 exactly when not Matchable.
uint32_t SampledLanes(const RefPatch& patch, float min_ref_variance);
// The lanes BilateralNccCost runs for one level window of `count` samples (cost.cl SampledLanes).
int WindowSampleLanes(int count);
float BilateralNccCost(const RefPatch& patch, int level, int x, int y, const Mat3& h,
                       const float* src, int src_width, int src_height,
                       float min_ref_variance = 1e-5f);
// C_ms: the mean over the window's levels.
float SourceCost(const RefPatch& patch, const WindowParams& window, int x,
                 int y, const Vec4& plane, const float* source_params, const Pyramid& src);
float GeometricCost(const Intrinsics& Kr, int x, int y, const Vec4& plane,
                    const float* source_params, const float* src_depth, int src_width,
                    int src_height, float max_cost);

}  // namespace sdmvs::reference
