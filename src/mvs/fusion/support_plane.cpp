// RemoveSupportPlane: point-plane hypotheses at Philox-random indices, scored on a strided
// subset, the best valid one refined by least squares on all its inliers, then the capture
// test about its normal. See include/sdmvs/mvs/support_plane.h for the tests and constants.
#include "sdmvs/mvs/fusion/support_plane.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "mvs/reference/rng_reference.h"
#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Degrees(double radians) { return radians * 180.0 / kPi; }

struct Plane {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();  // unit, toward the cameras
  double offset = 0;
};

// Two unit vectors spanning the plane with unit normal n (e1, e2, n right-handed).
void PlaneBasis(const Eigen::Vector3d& n, Eigen::Vector3d* e1, Eigen::Vector3d* e2) {
  *e1 = n.cross(Eigen::Vector3d::UnitX());
  if (e1->norm() < 0.5) *e1 = n.cross(Eigen::Vector3d::UnitY());
  e1->normalize();
  *e2 = n.cross(*e1);
}

// Orients `plane` toward the cameras; false when they are not all on one side, at least
// `clearance` off it.
bool FacesEveryCamera(const std::vector<Eigen::Vector3d>& centres, double clearance, Plane* plane) {
  if (centres.empty()) return false;
  const double first = plane->n.dot(centres[0]) - plane->offset;
  if (first < 0) {
    plane->n = -plane->n;
    plane->offset = -plane->offset;
  }
  for (const Eigen::Vector3d& c : centres) {
    if (!(plane->n.dot(c) - plane->offset >= clearance)) return false;
  }
  return true;
}

struct PlaneScore {
  size_t inliers = 0;
  size_t above = 0;  // off the plane, on the cameras' side
  size_t below = 0;
  double AboveFraction() const {
    return above + below > 0 ? static_cast<double>(above) / static_cast<double>(above + below) : 1.0;
  }
};

PlaneScore Score(const std::vector<Eigen::Vector3d>& points, const Plane& plane, double distance) {
  PlaneScore s;
  for (const Eigen::Vector3d& p : points) {
    const double r = plane.n.dot(p) - plane.offset;
    if (std::abs(r) < distance) ++s.inliers;
    else if (r > 0) ++s.above;
    else ++s.below;
  }
  return s;
}

// Least-squares plane through the inliers of `plane` (smallest eigenvector of their
// covariance), keeping its orientation; false when there are fewer than 3.
bool Refit(const std::vector<Eigen::Vector3d>& points, double distance, Plane* plane) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  size_t n = 0;
  for (const Eigen::Vector3d& p : points) {
    if (std::abs(plane->n.dot(p) - plane->offset) < distance) {
      mean += p;
      ++n;
    }
  }
  if (n < 3) return false;
  mean /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) {
    if (std::abs(plane->n.dot(p) - plane->offset) < distance) cov += (p - mean) * (p - mean).transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d normal = eig.eigenvectors().col(0);
  if (normal.dot(plane->n) < 0) normal = -normal;
  plane->n = normal.normalized();
  plane->offset = plane->n.dot(mean);
  return true;
}

// Per point: does it lie over the object's footprint on the plane? The plane is cut into
// square cells of side `distance`; a cell is footprint when at least min_footprint_points
// points lie over it between footprint_min_height and footprint_height times `distance`
// above the plane (the object's lowest part; the support's own noise stays below that), and
// so are the cells
// within footprint_dilation of such a cell.
std::vector<uint8_t> Footprint(const std::vector<Eigen::Vector3d>& points, const Plane& plane,
                               double distance, const SupportPlaneOptions& o) {
  Eigen::Vector3d e1, e2;
  PlaneBasis(plane.n, &e1, &e2);
  double u0 = INFINITY, v0 = INFINITY, u1 = -INFINITY, v1 = -INFINITY;
  for (const Eigen::Vector3d& p : points) {
    u0 = std::min(u0, e1.dot(p));
    u1 = std::max(u1, e1.dot(p));
    v0 = std::min(v0, e2.dot(p));
    v1 = std::max(v1, e2.dot(p));
  }
  const auto cell_of = [&](double c, double c0) { return static_cast<int64_t>(std::floor((c - c0) / distance)); };
  const int64_t nu = cell_of(u1, u0) + 1, nv = cell_of(v1, v0) + 1;
  std::vector<uint8_t> out(points.size(), 0);
  // A cloud cropped to the region spans at most ~173 x 173 cells (the region's diagonal over
  // 1 % of its longest side); one far wider (over 2^24 cells, 80 MiB of counts) is not one
  // the distance was made for: no footprint, the full band everywhere.
  if (nu * nv > (int64_t{1} << 24)) return out;
  std::vector<int> count(static_cast<size_t>(nu * nv), 0);
  std::vector<int64_t> cell(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    cell[i] = cell_of(e1.dot(points[i]), u0) * nv + cell_of(e2.dot(points[i]), v0);
    const double height = plane.n.dot(points[i]) - plane.offset;
    if (height >= o.footprint_min_height * distance && height < o.footprint_height * distance) ++count[cell[i]];
  }
  std::vector<uint8_t> foot(count.size(), 0);
  const int64_t d = o.footprint_dilation;
  for (int64_t a = 0; a < nu; ++a) {
    for (int64_t b = 0; b < nv; ++b) {
      if (count[a * nv + b] < o.min_footprint_points) continue;
      for (int64_t x = std::max<int64_t>(0, a - d); x <= std::min(nu - 1, a + d); ++x) {
        for (int64_t y = std::max<int64_t>(0, b - d); y <= std::min(nv - 1, b + d); ++y) foot[x * nv + y] = 1;
      }
    }
  }
  for (size_t i = 0; i < points.size(); ++i) out[i] = foot[cell[i]];
  return out;
}

std::string Percent(double fraction) {
  std::ostringstream s;
  s.precision(3);
  s << 100.0 * fraction << " %";
  return s.str();
}

}  // namespace

void SupportPlaneOptions::Check() const {
  Require(mode == "auto" || mode == "remove" || mode == "keep",
          "--support_plane must be one of auto, remove, keep; got '" + mode + "'");
  Require(std::isfinite(distance_fraction) && distance_fraction > 0 && distance_fraction < 0.5,
          "support plane: distance_fraction must be in (0, 0.5)");
  Require(std::isfinite(removal_fraction) && removal_fraction >= 0 && removal_fraction <= 1,
          "support plane: removal_fraction must be in [0, 1]");
  Require(std::isfinite(footprint_min_height) && std::isfinite(footprint_height) &&
              footprint_min_height >= 0 && footprint_height > footprint_min_height,
          "support plane: footprint_height must be above footprint_min_height >= 0");
  Require(footprint_dilation >= 0, "support plane: footprint_dilation must be >= 0");
  Require(min_footprint_points >= 1, "support plane: min_footprint_points must be >= 1");
  Require(min_inlier_fraction > 0 && min_inlier_fraction <= 1,
          "support plane: min_inlier_fraction must be in (0, 1]");
  Require(min_above_fraction >= 0 && min_above_fraction <= 1,
          "support plane: min_above_fraction must be in [0, 1]");
  Require(max_axis_angle > 0 && max_axis_angle <= 90, "support plane: max_axis_angle must be in (0, 90]");
  Require(max_azimuth_gap > 0 && max_azimuth_gap <= 360,
          "support plane: max_azimuth_gap must be in (0, 360]");
  Require(max_elevation > 0 && max_elevation <= 90, "support plane: max_elevation must be in (0, 90]");
  Require(hypotheses >= 1, "support plane: hypotheses must be >= 1");
  Require(max_scored_points >= 100, "support plane: max_scored_points must be >= 100");
}

void SupportPlaneOptions::Print() const {
  std::cout << "[SupportPlane]\n  mode = " << mode << "\n  distance_fraction = " << distance_fraction
            << "\n  removal_fraction = " << removal_fraction
            << "\n  footprint_min_height = " << footprint_min_height
            << "\n  footprint_height = " << footprint_height << "\n  footprint_dilation = " << footprint_dilation
            << "\n  min_footprint_points = " << min_footprint_points << "\n  min_inlier_fraction = " << min_inlier_fraction
            << "\n  min_above_fraction = " << min_above_fraction << "\n  max_axis_angle = " << max_axis_angle
            << "\n  max_azimuth_gap = " << max_azimuth_gap << "\n  max_elevation = " << max_elevation
            << "\n  hypotheses = " << hypotheses << "\n  max_scored_points = " << max_scored_points
            << "\n  seed = " << seed << "\n";
}

bool ObjectCentricCapture(const Model& model, const Eigen::Vector3d& centre,
                          const Eigen::Vector3d& normal, const SupportPlaneOptions& options,
                          std::string* why) {
  const auto fail = [&](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  if (model.views.size() < 3) return fail("fewer than 3 cameras");
  // Azimuths about the normal in the plane through `centre`.
  Eigen::Vector3d e1, e2;
  PlaneBasis(normal, &e1, &e2);
  std::vector<double> azimuth;
  for (const View& view : model.views) {
    const Eigen::Vector3d c = view.camera.Center();
    const Eigen::Vector3d to_centre = centre - c;
    if (!(to_centre.norm() > 0)) return fail("a camera sits at the region's centre");
    const Eigen::Vector3d axis = view.camera.R.row(2).transpose();  // optical axis, world
    const double axis_angle = Degrees(std::acos(std::clamp(axis.dot(to_centre.normalized()), -1.0, 1.0)));
    if (axis_angle > options.max_axis_angle) {
      return fail("camera of '" + view.name + "' looks " + std::to_string(std::lround(axis_angle)) +
                  " deg away from the region's centre");
    }
    const Eigen::Vector3d from_centre = -to_centre;
    const double elevation =
        Degrees(std::asin(std::clamp(std::abs(normal.dot(from_centre)) / from_centre.norm(), 0.0, 1.0)));
    if (elevation > options.max_elevation) {
      return fail("camera of '" + view.name + "' looks down the plane's normal (" +
                  std::to_string(std::lround(elevation)) + " deg elevation)");
    }
    azimuth.push_back(Degrees(std::atan2(e2.dot(from_centre), e1.dot(from_centre))));
  }
  std::sort(azimuth.begin(), azimuth.end());
  double gap = azimuth.front() + 360.0 - azimuth.back();
  for (size_t i = 1; i < azimuth.size(); ++i) gap = std::max(gap, azimuth[i] - azimuth[i - 1]);
  if (gap > options.max_azimuth_gap) {
    return fail("the cameras do not surround the region (" + std::to_string(std::lround(gap)) +
                " deg without a camera)");
  }
  return true;
}

SupportPlane RemoveSupportPlane(PointCloud* cloud, const Model& model, const Eigen::Vector3d& roi_min,
                                const Eigen::Vector3d& roi_max, const SupportPlaneOptions& options) {
  options.Check();
  SupportPlane result;
  const Eigen::Vector3d extent = roi_max - roi_min;
  result.distance = options.distance_fraction * extent.maxCoeff();
  result.removal_distance = options.removal_fraction * result.distance;
  if (options.mode == "keep") {
    result.reason = "--support_plane keep";
    return result;
  }
  const size_t n = cloud->points.size();
  if (cloud->normals.size() != n || n < 100) {
    result.reason = n < 100 ? "fewer than 100 points" : "the cloud has no normals";
    return result;
  }
  if (!(result.distance > 0)) {
    result.reason = "the region is empty";
    return result;
  }
  std::vector<Eigen::Vector3d> centres;
  for (const View& view : model.views) centres.push_back(view.camera.Center());
  const double clearance = 5.0 * result.distance;

  std::vector<Eigen::Vector3d> points(n);
  for (size_t i = 0; i < n; ++i) points[i] = cloud->points[i].cast<double>();
  const size_t stride = (n + options.max_scored_points - 1) / options.max_scored_points;
  std::vector<Eigen::Vector3d> scored;
  for (size_t i = 0; i < n; i += stride) scored.push_back(points[i]);

  // The best valid hypothesis on the subset.
  Plane best;
  size_t best_inliers = 0;
  for (int h = 0; h < options.hypotheses; ++h) {
    const reference::Uint4 bits =
        reference::Philox4x32({static_cast<uint32_t>(h), 0x5u, 0u, 0u}, {options.seed, 0x9e3779b9u});
    const size_t i = ((static_cast<uint64_t>(bits[0]) << 32) | bits[1]) % n;
    const Eigen::Vector3d normal = cloud->normals[i].cast<double>();
    if (!(normal.norm() > 0.5)) continue;
    Plane plane;
    plane.n = normal.normalized();
    plane.offset = plane.n.dot(points[i]);
    if (!FacesEveryCamera(centres, clearance, &plane)) continue;
    const PlaneScore s = Score(scored, plane, result.distance);
    if (s.inliers <= best_inliers || s.AboveFraction() < options.min_above_fraction) continue;
    best = plane;
    best_inliers = s.inliers;
  }
  if (best_inliers == 0) {
    result.reason = "no plane with every camera on one side and the points above it";
    return result;
  }
  // Least squares on all points while that gains inliers (at most 5 rounds per band): the
  // hypothesis's normal is one fused point's, a few degrees off. First in the inlier band,
  // then in half of it: the object's lowest points lie inside the band on one side only and
  // would lift the plane (by 3 mm in an 11 mm band in the test's box on a disc).
  for (const double band : {result.distance, 0.5 * result.distance}) {
    size_t inliers = Score(points, best, band).inliers;
    for (int round = 0; round < 5; ++round) {
      Plane refit = best;
      if (!Refit(points, band, &refit)) break;
      const size_t refit_inliers = Score(points, refit, band).inliers;
      if (refit_inliers < inliers) break;
      const bool gained = refit_inliers > inliers;
      best = refit;
      inliers = refit_inliers;
      if (!gained) break;
    }
  }
  result.normal = best.n;
  result.offset = best.offset;
  const PlaneScore s = Score(points, best, result.distance);
  result.inliers = s.inliers;
  const Eigen::Vector3d centre = 0.5 * (roi_min + roi_max);
  std::string why;
  result.object_centric = ObjectCentricCapture(model, centre, best.n, options, &why);
  if (!FacesEveryCamera(centres, clearance, &best) || best.n.dot(result.normal) < 0) {
    result.reason = "the refined plane has cameras on both sides";
    return result;
  }
  if (static_cast<double>(s.inliers) < options.min_inlier_fraction * static_cast<double>(n)) {
    result.reason = "the best plane holds " + Percent(static_cast<double>(s.inliers) / n) +
                    " of the points (below " + Percent(options.min_inlier_fraction) + ")";
    return result;
  }
  if (s.AboveFraction() < options.min_above_fraction) {
    result.reason = "the best plane has " + Percent(1.0 - s.AboveFraction()) +
                    " of the other points under it";
    return result;
  }
  result.found = true;
  if (options.mode == "auto" && !result.object_centric) {
    result.reason = "not an object-centric capture: " + why;
    return result;
  }

  const std::vector<uint8_t> footprint = Footprint(points, best, result.distance, options);
  std::vector<uint8_t> keep(n);
  for (size_t i = 0; i < n; ++i) {
    const double height = best.n.dot(points[i]) - best.offset;
    keep[i] = height >= (footprint[i] ? result.removal_distance : result.distance);
  }
  KeepPoints(cloud, keep);
  result.removed_points = n - cloud->points.size();
  result.removed = true;
  return result;
}

}  // namespace sdmvs
