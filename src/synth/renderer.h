// Ray-casting renderer of the synthetic scenes. Colour = albedo x (ambient + diffuse x
// max(0, n.l)) with one fixed directional light: view-independent, so a surface point has
// the same colour in every view. Pixels average supersample x supersample rays (box filter);
// GT depth, normal and label come from the ray through the pixel centre (u + 0.5, v + 0.5).
#pragma once
#include <Eigen/Core>

#include "sdmvs/core/camera.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "synth/scene_geometry.h"

namespace sdmvs::synth {

struct Lighting {
  Eigen::Vector3d to_light = Eigen::Vector3d(0.4, 0.5, 0.75).normalized();  // unit, world
  double ambient = 0.35;  // share of the albedo seen by surfaces facing away from the light
  double diffuse = 0.65;  // Lambertian share at normal incidence
};

// Ray through continuous image coordinates (x, y); its direction has camera-frame z = 1, so
// the hit parameter t equals the camera-z depth.
Ray PixelRay(const Camera& camera, double x, double y);
// Display colour (0..1 per channel) of the sky along `direction` (world frame, any length):
// an overcast sky, untextured, brightening smoothly from the zenith to the horizon.
Eigen::Vector3d SkyColour(const Eigen::Vector3d& direction);
// Display colour (0..1 per channel) of a hit.
Eigen::Vector3d ShadedColour(const SceneGeometry& geometry, const Hit& hit,
                             const Lighting& lighting = Lighting());
// Renders one view: rgb, depth, normal (camera frame, facing the camera) and labels.
// Pixels whose centre ray misses (only with an open sky) get depth 0, label 0.
SynthView RenderView(const SceneGeometry& geometry, const Camera& camera, int supersample,
                     const Lighting& lighting = Lighting());

}  // namespace sdmvs::synth
