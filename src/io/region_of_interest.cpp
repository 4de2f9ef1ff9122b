#include "sdmvs/io/region_of_interest.h"

#include <algorithm>
#include <cmath>

#include "sdmvs/core/error.h"

namespace sdmvs {

void SparseRoiOptions::Check() const {
  Require(std::isfinite(trim_fraction) && trim_fraction >= 0 && trim_fraction < 0.5,
          "roi trim_fraction must be in [0, 0.5), got " + std::to_string(trim_fraction));
  Require(std::isfinite(margin) && margin >= 0,
          "--roi_margin must be >= 0 (a fraction of the sparse box's extent), got " +
              std::to_string(margin));
  Require(std::isfinite(min_extent_fraction) && min_extent_fraction >= 0 && min_extent_fraction <= 1,
          "roi min_extent_fraction must be in [0, 1], got " + std::to_string(min_extent_fraction));
  Require(min_points >= 1, "roi min_points must be >= 1, got " + std::to_string(min_points));
}

SparseRoi EstimateSparseRoi(const std::vector<SparsePoint>& points, const SparseRoiOptions& options) {
  options.Check();
  SparseRoi roi;
  std::vector<std::vector<double>> axis(3);
  for (const SparsePoint& p : points) {
    if (!p.xyz.allFinite()) continue;
    for (int a = 0; a < 3; ++a) axis[a].push_back(p.xyz[a]);
  }
  roi.points = static_cast<int>(axis[0].size());
  if (roi.points < options.min_points) return roi;
  // The same number of points is cut at each end of every axis: floor(trim * n).
  const size_t cut = static_cast<size_t>(std::floor(options.trim_fraction * roi.points));
  for (int a = 0; a < 3; ++a) {
    std::sort(axis[a].begin(), axis[a].end());
    roi.min[a] = axis[a][cut];
    roi.max[a] = axis[a][axis[a].size() - 1 - cut];
  }
  const Eigen::Vector3d extent = roi.max - roi.min;
  // All points at one place (or on a line through it along an axis) say nothing about where
  // the scene ends.
  if (!(extent.maxCoeff() > 0)) return roi;
  const double floor_extent = options.min_extent_fraction * extent.maxCoeff();
  for (int a = 0; a < 3; ++a) {
    const double grow = options.margin * std::max(extent[a], floor_extent);
    roi.min[a] -= grow;
    roi.max[a] += grow;
  }
  roi.found = true;
  return roi;
}

}  // namespace sdmvs
