// CGAL::grid_simplify_point_set behind CleanPointCloud (one CGAL algorithm per unit).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/grid_simplify_point_set.h>
#include <CGAL/property_map.h>

#include <algorithm>
#include <utility>

#include "geometry/cgal_steps.h"

namespace sdmvs::geometry_internal {

std::vector<size_t> GridSimplifyKeep(const std::vector<Eigen::Vector3f>& points, double cell) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Item = std::pair<Kernel::Point_3, size_t>;
  std::vector<Item> items;
  items.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    items.emplace_back(Kernel::Point_3(points[i].x(), points[i].y(), points[i].z()), i);
  }
  if (items.empty()) return {};
  auto first_removed = CGAL::grid_simplify_point_set(
      items, cell, CGAL::parameters::point_map(CGAL::First_of_pair_property_map<Item>()));
  std::vector<size_t> keep;
  for (auto it = items.begin(); it != first_removed; ++it) keep.push_back(it->second);
  std::sort(keep.begin(), keep.end());
  return keep;
}

}  // namespace sdmvs::geometry_internal
