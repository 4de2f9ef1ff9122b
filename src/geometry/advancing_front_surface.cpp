// CGAL advancing-front surface reconstruction (Cohen-Steiner & Da) behind ReconstructSurface
// (one CGAL algorithm per unit).
#include <CGAL/Advancing_front_surface_reconstruction.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <array>
#include <iterator>

#include "geometry/cgal_steps.h"
#include "sdmvs/core/error.h"

namespace sdmvs::geometry_internal {

Mesh AdvancingFrontSurface(const std::vector<Eigen::Vector3f>& points, double radius_ratio_bound,
                           double beta) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  Require(points.size() >= 4, "advancing-front reconstruction needs at least 4 points, got " +
                                  std::to_string(points.size()));
  std::vector<Kernel::Point_3> input;
  input.reserve(points.size());
  for (const Eigen::Vector3f& p : points) input.emplace_back(p.x(), p.y(), p.z());

  std::vector<std::array<std::size_t, 3>> facets;
  CGAL::advancing_front_surface_reconstruction(input.begin(), input.end(),
                                               std::back_inserter(facets),
                                               radius_ratio_bound, beta);
  // Facets index the input points (the triangulation keeps their order as vertex info).
  Mesh mesh;
  mesh.vertices = points;
  mesh.faces.reserve(facets.size());
  for (const auto& f : facets) {
    mesh.faces.push_back({static_cast<uint32_t>(f[0]), static_cast<uint32_t>(f[1]),
                          static_cast<uint32_t>(f[2])});
  }
  return mesh;
}

}  // namespace sdmvs::geometry_internal
