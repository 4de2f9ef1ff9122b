#include "mvs/source_params.h"

namespace sdmvs {

std::array<float, kSourceParamStride> PackSourceParams(const Camera& ref, const Camera& src) {
  const Eigen::Matrix3d R_rs = src.R * ref.R.transpose();
  const Eigen::Vector3d t_rs = src.R * (ref.Center() - src.Center());
  std::array<float, kSourceParamStride> p{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) p[3 * r + c] = static_cast<float>(R_rs(r, c));
    p[9 + r] = static_cast<float>(t_rs(r));
  }
  p[12] = static_cast<float>(src.fx());
  p[13] = static_cast<float>(src.fy());
  p[14] = static_cast<float>(src.cx());
  p[15] = static_cast<float>(src.cy());
  return p;
}

}  // namespace sdmvs
