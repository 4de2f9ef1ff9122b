#include "synth/camera_rig.h"

#include <Eigen/Geometry>
#include <cmath>

namespace sdmvs::synth {

Eigen::Vector3d RingCameraCentre(const SynthOptions& options, int view) {
  constexpr double kDegree = 3.14159265358979323846 / 180.0;
  const double azimuth = (view - 0.5 * (options.num_views - 1)) * options.view_spacing * kDegree;
  const double height = options.camera_height +
                        (view % 2 == 1 ? 0.5 : -0.5) * options.camera_height_step;
  const Eigen::Vector3d target = LookAtPoint();
  return Eigen::Vector3d(target.x() + options.ring_radius * std::sin(azimuth),
                         target.y() + options.ring_radius * std::cos(azimuth), height);
}

std::vector<Camera> MakeRingCameras(const SynthOptions& options) {
  const double focal = options.focal > 0 ? options.focal : 0.9 * options.width;
  std::vector<Camera> cameras;
  for (int i = 0; i < options.num_views; ++i) {
    const Eigen::Vector3d centre = RingCameraCentre(options, i);
    // COLMAP camera frame: x right, y down, z forward; rows of R are those axes in the world.
    const Eigen::Vector3d forward = (LookAtPoint() - centre).normalized();
    const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d down = forward.cross(right);
    Camera camera;
    camera.width = options.width;
    camera.height = options.height;
    camera.K << focal, 0, 0.5 * options.width, 0, focal, 0.5 * options.height, 0, 0, 1;
    camera.R.row(0) = right.transpose();
    camera.R.row(1) = down.transpose();
    camera.R.row(2) = forward.transpose();
    camera.t = -camera.R * centre;
    cameras.push_back(camera);
  }
  return cameras;
}

}  // namespace sdmvs::synth
