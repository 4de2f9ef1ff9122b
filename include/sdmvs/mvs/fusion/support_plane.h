// The plane an object stands on, found in its fused cloud and removed from it. A ring of
// cameras around an object (the Middlebury temple and dino, a turntable rig) also sees the
// platform under it; that platform is real, well-textured surface, so PatchMatch reconstructs
// it and the region of interest (region_of_interest.h) can only cut it where it leaves the box.
// On the temple the platform is 4 % of the cropped cloud (and nearly every point outside the
// object's box is on it). A user scanning an object wants the object, so fusion removes
// the support when the capture is object-centric and the cloud has a plane that is one:
//  * the capture: every camera looks at the region's centre (optical axis within
//    max_axis_angle of the ray to it), and seen from that centre the cameras surround it
//    (largest gap between their azimuths about the plane normal <= max_azimuth_gap) without
//    looking straight down the normal (elevation <= max_elevation). A room scan, a facade or
//    a forward-facing rig (Middlebury Art and Aloe, the synthetic scenes) fails this;
//  * the plane: the most inliers (points within `distance` of it) among planes that have
//    every camera on one side, at least min_inlier_fraction of the points on it, and at
//    least min_above_fraction of the points off it on the cameras' side (the object stands
//    on it; a wall behind a scene or a horizontal face of the object has points on both).
// Removed: the points on the plane or beyond it (signed distance toward the cameras below
// `distance`, or below removal_fraction * `distance` over the object's footprint), i.e. the
// support, whatever lies under it, and the object's lowest sliver. Deterministic: hypotheses are the points' own planes (position and normal) at
// counter-based random indices (Philox, seeded), refined by least squares.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sdmvs/core/model.h"
#include "sdmvs/io/ply.h"

namespace sdmvs {

struct SupportPlaneOptions {
  // auto: remove when the capture is object-centric (above) and a support plane is found;
  // remove: also for other captures (a support plane is still required); keep: never.
  std::string mode = "auto";
  // Inlier distance, as a fraction of the region's longest side: the temple's platform points
  // lie within 0.6 / 1.3 / 2.8 mm of their plane (median / 90 % / 99 %) in a 231 mm region,
  // so 1 % (2.3 mm) finds and fits the plane on nearly all of it.
  double distance_fraction = 0.01;
  // Removed: points less than the inlier distance above the plane, except over the object's
  // footprint, where less than removal_fraction times it. The footprint: cells of the plane
  // (side: the inlier distance) with at least min_footprint_points points between
  // footprint_min_height and footprint_height inlier distances above it, grown by
  // footprint_dilation cells. The temple's base starts right above its platform: of the
  // 2,511 points 1.2-2.3 mm above it, 2,388 lie inside the temple's tight box, while away
  // from the temple the platform's points rise to 3.5 mm (the full method's; 1.5 inlier
  // distances). Chosen on the temple (its default maps / the full method's): the
  // inner band everywhere leaves 617 / 838 points beyond the box + 5 mm, the full band
  // everywhere cuts 2,408 / 2,413 of the temple's; the footprint from 1 inlier distance up
  // leaves 8 / 61 and cuts none, from 1.5 up 8 / 22 and none.
  double removal_fraction = 0.5;
  double footprint_min_height = 1.5;  // inlier distances
  double footprint_height = 4;        // inlier distances
  int footprint_dilation = 2;    // cells
  int min_footprint_points = 3;
  double min_inlier_fraction = 0.02;  // of the points: the temple's platform is 9.1 %
  // Of the points off the plane, the share on the cameras' side: temple 0.992; the dino's
  // best plane (its base's top, 0.906, with the base's side below it) is not removed.
  double min_above_fraction = 0.97;
  double max_axis_angle = 20;    // degrees; the rings: <= 2.3, Art / Aloe 10.5 / 7.8
  double max_azimuth_gap = 120;  // degrees; the rings: 24-42, every other scene here >= 204
  double max_elevation = 75;     // degrees above the plane, seen from the region's centre
  int hypotheses = 400;          // point planes tried; the platform at 9 % is hit ~36 times
  int max_scored_points = 50000; // hypotheses are scored on a strided subset of this size
  uint32_t seed = 1;             // Philox key of the hypothesis indices

  void Check() const;  // throws Error naming the field (--support_plane for mode)
  void Print() const;  // "  name = value" per field
};

struct SupportPlane {
  bool object_centric = false;  // the capture test, for the plane found (or the best one tried)
  bool found = false;           // a plane passing every plane test
  bool removed = false;         // found, and removed (mode and object_centric allowed it)
  std::string reason;           // why nothing was removed, for the log; empty when removed
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit, toward the cameras
  double offset = 0;            // plane normal . X = offset (world units)
  double distance = 0;          // world units: the inlier distance used
  double removal_distance = 0;  // world units: the band removed over the object's footprint
  size_t inliers = 0;           // points within `distance` of the plane
  size_t removed_points = 0;    // points on or beyond the plane (only when removed)
};

// Finds the support plane of `cloud` (its points and normals; a cloud without normals has
// none) for the cameras of `model`, inside the region [roi_min, roi_max], and removes its
// points from the cloud when options allow. The cloud keeps its order otherwise.
SupportPlane RemoveSupportPlane(PointCloud* cloud, const Model& model, const Eigen::Vector3d& roi_min,
                                const Eigen::Vector3d& roi_max, const SupportPlaneOptions& options);

// The capture test alone: do the cameras surround the point `centre` about `normal` (unit),
// all looking at it? `why` (optional) gets the first failing test.
bool ObjectCentricCapture(const Model& model, const Eigen::Vector3d& centre,
                          const Eigen::Vector3d& normal, const SupportPlaneOptions& options,
                          std::string* why = nullptr);

}  // namespace sdmvs
