// Region of interest from the sparse points: where fusion keeps points when the user gives no
// --bbox. An object capture (the Middlebury rings, the walnut) also sees its support and the
// room around it; the sparse points say where the cameras agreed there is something to
// reconstruct, so the fused cloud is cropped to their box, grown by a margin.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "sdmvs/core/model.h"

namespace sdmvs {

struct SparseRoiOptions {
  // Fraction of the points cut off at each end of each axis before the box is taken (stray
  // triangulations: 7 of the temple's 1,444 points lie off the object, up to 11 cm away).
  double trim_fraction = 0.005;
  // Growth on each side, as a fraction of the trimmed box's extent along that axis (the
  // sparse points under-sample dark and untextured parts: the walnut's reference surface
  // reaches 7 mm, 27 % of that extent, beyond its sparse points' box).
  double margin = 0.25;
  // Every axis grows by at least margin * this fraction of the box's longest extent, so that
  // points on a nearly flat scene (a wall, terrain from above) keep some room off the plane.
  double min_extent_fraction = 0.25;
  // Fewer points than this give no region (too few to say where the scene is).
  int min_points = 50;

  void Check() const;  // throws Error naming the field
};

struct SparseRoi {
  bool found = false;      // false: fewer than min_points points; min/max unset
  int points = 0;          // sparse points the box was taken from
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();  // world units
};

// The grown, trimmed axis-aligned box of the points. Deterministic (sorting, no sampling).
SparseRoi EstimateSparseRoi(const std::vector<SparsePoint>& points, const SparseRoiOptions& options);

}  // namespace sdmvs
