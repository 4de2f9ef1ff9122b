// CGAL::mst_orient_normals behind CleanPointCloud (one CGAL algorithm per unit).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/mst_orient_normals.h>
#include <CGAL/property_map.h>

#include <tuple>

#include "geometry/cgal_steps.h"

namespace sdmvs::geometry_internal {

size_t MstOrientNormals(const std::vector<Eigen::Vector3f>& points,
                        std::vector<Eigen::Vector3f>* normals, int k, std::vector<bool>* oriented) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Item = std::tuple<Kernel::Point_3, Kernel::Vector_3, size_t>;
  std::vector<Item> items;
  items.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f& p = points[i];
    const Eigen::Vector3f& n = (*normals)[i];
    items.emplace_back(Kernel::Point_3(p.x(), p.y(), p.z()), Kernel::Vector_3(n.x(), n.y(), n.z()), i);
  }
  oriented->assign(points.size(), false);
  if (items.empty()) return 0;
  // The algorithm moves the points it could not orient to the end of the range.
  auto first_unoriented = CGAL::mst_orient_normals(
      items, static_cast<unsigned int>(k),
      CGAL::parameters::point_map(CGAL::Nth_of_tuple_property_map<0, Item>())
          .normal_map(CGAL::Nth_of_tuple_property_map<1, Item>()));
  for (auto it = items.begin(); it != items.end(); ++it) {
    const size_t i = std::get<2>(*it);
    const Kernel::Vector_3& n = std::get<1>(*it);
    (*normals)[i] = Eigen::Vector3f(static_cast<float>(n.x()), static_cast<float>(n.y()),
                                    static_cast<float>(n.z()));
    (*oriented)[i] = it < first_unoriented;
  }
  return static_cast<size_t>(items.end() - first_unoriented);
}

}  // namespace sdmvs::geometry_internal
