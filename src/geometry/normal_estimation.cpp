// CGAL::jet_estimate_normals behind CleanPointCloud (one CGAL algorithm per unit).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/jet_estimate_normals.h>
#include <CGAL/property_map.h>

#include <utility>

#include "geometry/cgal_steps.h"

namespace sdmvs::geometry_internal {

std::vector<Eigen::Vector3f> JetNormals(const std::vector<Eigen::Vector3f>& points, int k) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Item = std::pair<Kernel::Point_3, Kernel::Vector_3>;
  std::vector<Item> items;
  items.reserve(points.size());
  for (const Eigen::Vector3f& p : points) {
    items.emplace_back(Kernel::Point_3(p.x(), p.y(), p.z()), Kernel::Vector_3(0, 0, 0));
  }
  if (!items.empty()) {
    CGAL::jet_estimate_normals<CGAL::Sequential_tag>(
        items, static_cast<unsigned int>(k),
        CGAL::parameters::point_map(CGAL::First_of_pair_property_map<Item>())
            .normal_map(CGAL::Second_of_pair_property_map<Item>()));
  }
  // The range keeps its order, so item i is still point i.
  std::vector<Eigen::Vector3f> normals;
  normals.reserve(items.size());
  for (const Item& item : items) {
    Eigen::Vector3f n(static_cast<float>(item.second.x()), static_cast<float>(item.second.y()),
                      static_cast<float>(item.second.z()));
    const float length = n.norm();
    normals.push_back(length > 0 ? Eigen::Vector3f(n / length) : Eigen::Vector3f::Zero());
  }
  return normals;
}

}  // namespace sdmvs::geometry_internal
