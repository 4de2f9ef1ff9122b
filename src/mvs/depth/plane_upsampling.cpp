#include "sdmvs/mvs/depth/plane_upsampling.h"

#include <cmath>
#include <string>

#include <Eigen/Dense>

#include "sdmvs/core/error.h"

namespace sdmvs {

DenseMap UpsamplePlaneMaps(const DenseMap& coarse, const Camera& coarse_camera, const Camera& fine_camera) {
  Require(coarse.channels >= 4, "UpsamplePlaneMaps: expected depth + normal channels, got " +
                                    std::to_string(coarse.channels));
  Require(coarse.width == coarse_camera.width && coarse.height == coarse_camera.height,
          "UpsamplePlaneMaps: a " + std::to_string(coarse.width) + "x" + std::to_string(coarse.height) +
              " map for a " + std::to_string(coarse_camera.width) + "x" +
              std::to_string(coarse_camera.height) + " camera");
  const int W = fine_camera.width, H = fine_camera.height;
  DenseMap fine(W, H, coarse.channels);
  const Eigen::Matrix3d coarse_inv = coarse_camera.K.inverse();
  const Eigen::Matrix3d fine_inv = fine_camera.K.inverse();
  for (int y = 0; y < H; ++y) {
    const int yc = std::min(coarse.height - 1, static_cast<int>((y + 0.5) * coarse.height / H));
    for (int x = 0; x < W; ++x) {
      const int xc = std::min(coarse.width - 1, static_cast<int>((x + 0.5) * coarse.width / W));
      for (int c = 0; c < coarse.channels; ++c) fine.At(x, y, c) = coarse.At(xc, yc, c);
      const double depth = coarse.At(xc, yc, 0);
      if (!(depth > 0.0) || !std::isfinite(depth)) continue;
      const Eigen::Vector3d n(coarse.At(xc, yc, 1), coarse.At(xc, yc, 2), coarse.At(xc, yc, 3));
      const Eigen::Vector3d point = depth * (coarse_inv * Eigen::Vector3d(xc + 0.5, yc + 0.5, 1.0));
      const Eigen::Vector3d ray = fine_inv * Eigen::Vector3d(x + 0.5, y + 0.5, 1.0);
      const double facing = n.dot(ray);
      if (!(std::abs(facing) > 1e-6 * n.norm() * ray.norm())) continue;
      const double fine_depth = n.dot(point) / facing;  // ray z is 1: this is the depth
      if (fine_depth >= 0.5 * depth && fine_depth <= 2.0 * depth) {
        fine.At(x, y, 0) = static_cast<float>(fine_depth);
      }
    }
  }
  return fine;
}

}  // namespace sdmvs
