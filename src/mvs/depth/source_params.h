// Packing of one source view's geometry for the kernels (kernels/common.cl SRC_PARAM_STRIDE):
// [0..8] B = K_s R_rs K_r^-1 row-major and [9..11] k = K_s t_rs, with R_rs = R_s R_r^T and
// t_rs = R_s (C_r - C_s) (the plane-induced homography is B - k n^T K_r^-1 / d), [12..15] the
// reference's 1/fx, 1/fy, -cx/fx, -cy/fy, [16..24] C = K_r R_rs^T K_s^-1 row-major, [25..27]
// e = K_r R_rs^T t_rs (a source pixel at depth d_s back in the reference: K_r X_r = C (u_s, v_s,
// 1) d_s - e), [28..31] 0. Computed in double, stored as float.
#pragma once
#include <array>

#include "sdmvs/core/camera.h"

namespace sdmvs {

constexpr int kSourceParamStride = 32;
constexpr int kSourceInfoStride = 4;  // width, height, image offset, depth-map offset

std::array<float, kSourceParamStride> PackSourceParams(const Camera& ref, const Camera& src);

}  // namespace sdmvs
