// CGAL::remove_outliers behind CleanPointCloud (one CGAL algorithm per unit, see cgal_steps.h).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/property_map.h>
#include <CGAL/remove_outliers.h>

#include <algorithm>
#include <utility>

#include "geometry/cgal_steps.h"

namespace sdmvs::geometry_internal {

std::vector<size_t> OutlierRemovalKeep(const std::vector<Eigen::Vector3f>& points, int k,
                                       double percent, double distance) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Item = std::pair<Kernel::Point_3, size_t>;
  std::vector<Item> items;
  items.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    items.emplace_back(Kernel::Point_3(points[i].x(), points[i].y(), points[i].z()), i);
  }
  if (items.empty()) return {};
  // With a distance the percent cap is lifted to 100 so that the distance alone decides.
  const double cap = distance > 0 ? 100.0 : percent;
  auto first_removed = CGAL::remove_outliers<CGAL::Sequential_tag>(
      items, static_cast<unsigned int>(k),
      CGAL::parameters::point_map(CGAL::First_of_pair_property_map<Item>())
          .threshold_percent(cap)
          .threshold_distance(distance));
  std::vector<size_t> keep;
  keep.reserve(static_cast<size_t>(first_removed - items.begin()));
  for (auto it = items.begin(); it != first_removed; ++it) keep.push_back(it->second);
  std::sort(keep.begin(), keep.end());
  return keep;
}

}  // namespace sdmvs::geometry_internal
