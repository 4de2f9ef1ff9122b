// CGAL scale-space surface reconstruction (weighted-PCA smoothing + alpha-shape mesher)
// behind ReconstructSurface (one CGAL algorithm per unit).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Scale_space_reconstruction_3/Alpha_shape_mesher.h>
#include <CGAL/Scale_space_reconstruction_3/Weighted_PCA_smoother.h>
#include <CGAL/Scale_space_surface_reconstruction_3.h>

#include <algorithm>
#include <array>
#include <set>

#include "geometry/cgal_steps.h"
#include "sdmvs/core/error.h"

namespace sdmvs::geometry_internal {

Mesh ScaleSpaceSurface(const std::vector<Eigen::Vector3f>& points, int iterations, int neighbors,
                       int samples, bool separate_shells, bool force_manifold) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Reconstruction = CGAL::Scale_space_surface_reconstruction_3<Kernel>;
  using Smoother = CGAL::Scale_space_reconstruction_3::Weighted_PCA_smoother<Kernel>;
  using Mesher = CGAL::Scale_space_reconstruction_3::Alpha_shape_mesher<Kernel>;

  Require(points.size() >= 10, "scale-space reconstruction needs at least 10 points, got " +
                                   std::to_string(points.size()));
  std::vector<Kernel::Point_3> input;
  input.reserve(points.size());
  for (const Eigen::Vector3f& p : points) input.emplace_back(p.x(), p.y(), p.z());

  Reconstruction reconstruction(input.begin(), input.end());
  Smoother smoother(static_cast<unsigned int>(neighbors), static_cast<unsigned int>(samples));
  reconstruction.increase_scale(static_cast<std::size_t>(iterations), smoother);
  reconstruction.reconstruct_surface(Mesher(smoother.squared_radius(), separate_shells, force_manifold));

  // The smoothed points keep the input order, so the facets index the original points: the
  // surface interpolates the cloud at its own scale. The mesher emits a "singular" facet (open
  // space on both sides) once per side; one copy is kept.
  Mesh mesh;
  mesh.vertices = points;
  std::set<std::array<uint32_t, 3>> seen;
  for (auto it = reconstruction.facets_begin(); it != reconstruction.facets_end(); ++it) {
    const std::array<uint32_t, 3> face = {static_cast<uint32_t>((*it)[0]),
                                          static_cast<uint32_t>((*it)[1]),
                                          static_cast<uint32_t>((*it)[2])};
    std::array<uint32_t, 3> key = face;
    std::sort(key.begin(), key.end());
    if (seen.insert(key).second) mesh.faces.push_back(face);
  }
  return mesh;
}

}  // namespace sdmvs::geometry_internal
