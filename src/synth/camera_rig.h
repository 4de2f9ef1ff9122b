// Camera layout of the synthetic scenes: views on a horizontal arc around the +y axis, all
// looking at one point slightly above the floor, with alternating heights so that not all
// centres are coplanar (which would make every epipolar line nearly horizontal).
#pragma once
#include <Eigen/Core>
#include <vector>

#include "sdmvs/core/camera.h"
#include "sdmvs/synth/synthetic_scene.h"

namespace sdmvs::synth {

// The point every camera looks at (scene units).
inline Eigen::Vector3d LookAtPoint() { return Eigen::Vector3d(0.0, 0.0, 0.35); }

// Centre of view i (scene units).
Eigen::Vector3d RingCameraCentre(const SynthOptions& options, int view);
// All cameras, ordered along the arc from x < 0 to x > 0; view i at azimuth
// (i - (N - 1) / 2) * view_spacing degrees from the +y axis. fx = fy = focal (0.9 * width by
// default), principal point at the image centre.
std::vector<Camera> MakeRingCameras(const SynthOptions& options);

}  // namespace sdmvs::synth
