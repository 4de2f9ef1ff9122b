#include "mvs/depth/source_params.h"

#include <Eigen/LU>

namespace sdmvs {

std::array<float, kSourceParamStride> PackSourceParams(const Camera& ref, const Camera& src) {
  const Eigen::Matrix3d R_rs = src.R * ref.R.transpose();
  const Eigen::Vector3d t_rs = src.R * (ref.Center() - src.Center());
  std::array<float, kSourceParamStride> p{};
  const Eigen::Matrix3d B = src.K * R_rs * ref.K.inverse();
  const Eigen::Vector3d k = src.K * t_rs;
  const Eigen::Matrix3d C = ref.K * R_rs.transpose() * src.K.inverse();
  const Eigen::Vector3d e = ref.K * R_rs.transpose() * t_rs;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      p[3 * r + c] = static_cast<float>(B(r, c));
      p[16 + 3 * r + c] = static_cast<float>(C(r, c));
    }
    p[9 + r] = static_cast<float>(k(r));
    p[25 + r] = static_cast<float>(e(r));
  }
  p[12] = static_cast<float>(1.0 / ref.fx());
  p[13] = static_cast<float>(1.0 / ref.fy());
  p[14] = static_cast<float>(-ref.cx() / ref.fx());
  p[15] = static_cast<float>(-ref.cy() / ref.fy());
  return p;
}

}  // namespace sdmvs
