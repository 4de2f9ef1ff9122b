// Ground-truth surface samples and sparse points of a synthetic scene. Visibility is exact:
// a point is seen by a camera when it projects inside the image, lies in front, and the ray
// from the camera centre through it first hits the surface at the point itself (1e-4
// relative distance) -- the same test as comparing with the GT depth at that projection.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "sdmvs/core/camera.h"
#include "sdmvs/core/model.h"
#include "synth/scene_geometry.h"

namespace sdmvs::synth {

constexpr double kVisibilityTolerance = 1e-4;  // relative distance along the viewing ray

bool IsVisible(const SceneGeometry& geometry, const Camera& camera, const Eigen::Vector3d& X);

struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;            // unit, outward
  std::vector<std::array<uint8_t, 3>> colors;      // shaded colour, as rendered
  std::vector<uint16_t> labels;                    // instance id
  std::vector<std::vector<int>> views;             // indices of the cameras that see it
  // Estimated area of the surface seen by >= min_views cameras (scene units^2): the total
  // area times the share of candidates accepted.
  double visible_area = 0;
};

// `count` points uniformly distributed over the surface area that at least `min_views`
// cameras see (rejection sampling of area-uniform points). Throws Error when fewer were
// found after 200 * count tries.
SurfaceSamples SampleVisibleSurface(const SceneGeometry& geometry,
                                    const std::vector<Camera>& cameras, int count,
                                    int min_views, SplitMix64& rng);

// The samples as sparse points, each with its cameras as the track.
std::vector<SparsePoint> ToSparsePoints(const SurfaceSamples& samples);

}  // namespace sdmvs::synth
