// CGAL::bilateral_smooth_point_set behind CleanPointCloud (one CGAL algorithm per unit).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/bilateral_smooth_point_set.h>
#include <CGAL/property_map.h>

#include <utility>

#include "geometry/cgal_steps.h"

namespace sdmvs::geometry_internal {

double BilateralSmooth(std::vector<Eigen::Vector3f>* points, std::vector<Eigen::Vector3f>* normals,
                       int k, double sharpness_degrees) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Item = std::pair<Kernel::Point_3, Kernel::Vector_3>;
  std::vector<Item> items;
  items.reserve(points->size());
  for (size_t i = 0; i < points->size(); ++i) {
    const Eigen::Vector3f& p = (*points)[i];
    const Eigen::Vector3f& n = (*normals)[i];
    items.emplace_back(Kernel::Point_3(p.x(), p.y(), p.z()), Kernel::Vector_3(n.x(), n.y(), n.z()));
  }
  if (items.empty()) return 0;
  const double moved = CGAL::bilateral_smooth_point_set<CGAL::Sequential_tag>(
      items, static_cast<unsigned int>(k),
      CGAL::parameters::point_map(CGAL::First_of_pair_property_map<Item>())
          .normal_map(CGAL::Second_of_pair_property_map<Item>())
          .sharpness_angle(sharpness_degrees));
  // The algorithm updates in place and keeps the order.
  for (size_t i = 0; i < items.size(); ++i) {
    const Item& item = items[i];
    (*points)[i] = Eigen::Vector3f(static_cast<float>(item.first.x()), static_cast<float>(item.first.y()),
                                   static_cast<float>(item.first.z()));
    (*normals)[i] = Eigen::Vector3f(static_cast<float>(item.second.x()),
                                    static_cast<float>(item.second.y()),
                                    static_cast<float>(item.second.z()));
  }
  return moved;
}

}  // namespace sdmvs::geometry_internal
