// CGAL Poisson surface reconstruction (Kazhdan et al. 2006 as implemented by CGAL's
// Poisson_reconstruction_function + surface mesher) behind ReconstructSurface.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/facets_in_complex_2_to_triangle_mesh.h>
#include <CGAL/Implicit_surface_3.h>
#include <CGAL/Poisson_reconstruction_function.h>
#include <CGAL/Random.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_complex_2_in_triangulation_3.h>
#include <CGAL/Surface_mesh_default_triangulation_3.h>
#include <CGAL/make_surface_mesh.h>
#include <CGAL/property_map.h>

#include <cmath>
#include <utility>

#include "geometry/cgal_steps.h"
#include "sdmvs/core/error.h"

namespace sdmvs::geometry_internal {

Mesh PoissonSurface(const std::vector<Eigen::Vector3f>& points,
                    const std::vector<Eigen::Vector3f>& normals, double spacing, double angle,
                    double radius, double distance) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = Kernel::Point_3;
  using Item = std::pair<Point, Kernel::Vector_3>;
  using Function = CGAL::Poisson_reconstruction_function<Kernel>;
  using Triangulation = CGAL::Surface_mesher::Surface_mesh_default_triangulation_3_generator<Kernel>::Type;
  using Complex = CGAL::Surface_mesh_complex_2_in_triangulation_3<Triangulation>;
  using Surface = CGAL::Implicit_surface_3<Kernel, Function>;

  Require(points.size() == normals.size() && points.size() >= 10,
          "Poisson reconstruction needs at least 10 points with normals, got " +
              std::to_string(points.size()) + " points and " + std::to_string(normals.size()) +
              " normals");
  std::vector<Item> items;
  items.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    items.emplace_back(Point(points[i].x(), points[i].y(), points[i].z()),
                       Kernel::Vector_3(normals[i].x(), normals[i].y(), normals[i].z()));
  }

  // CGAL draws from its (thread-local) default generator while building the triangulation and
  // seeding the mesher; reseeding it makes the same cloud give the same mesh on every call.
  CGAL::get_default_random() = CGAL::Random(0);
  Function function(items.begin(), items.end(), CGAL::First_of_pair_property_map<Item>(),
                    CGAL::Second_of_pair_property_map<Item>());
  Require(function.compute_implicit_function(),
          "Poisson reconstruction: the linear solver failed (are the normals oriented?)");

  // Mesher set-up as in CGAL's poisson_surface_reconstruction_delaunay(): a bounding sphere
  // of 5 cloud radii around an inner point, dichotomy error 1/1000 of the distance bound.
  const Point inner_point = function.get_inner_point();
  const Kernel::Sphere_3 bounding_sphere = function.bounding_sphere();
  const double cloud_radius = std::sqrt(CGAL::to_double(bounding_sphere.squared_radius()));
  const double sphere_radius = 5.0 * cloud_radius;
  const double dichotomy_error = distance * spacing / 1000.0;
  Surface surface(function, Kernel::Sphere_3(inner_point, sphere_radius * sphere_radius),
                  dichotomy_error / sphere_radius);
  CGAL::Surface_mesh_default_criteria_3<Triangulation> criteria(angle, radius * spacing,
                                                                 distance * spacing);
  Triangulation triangulation;
  Complex complex(triangulation);
  CGAL::make_surface_mesh(complex, surface, criteria, CGAL::Manifold_with_boundary_tag());
  Require(triangulation.number_of_vertices() > 0,
          "Poisson reconstruction produced no surface (too few or badly oriented points?)");

  CGAL::Surface_mesh<Point> surface_mesh;
  CGAL::facets_in_complex_2_to_triangle_mesh(complex, surface_mesh);

  Mesh mesh;
  mesh.vertices.reserve(surface_mesh.number_of_vertices());
  for (auto v : surface_mesh.vertices()) {
    const Point& p = surface_mesh.point(v);
    mesh.vertices.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                               static_cast<float>(p.z()));
  }
  mesh.faces.reserve(surface_mesh.number_of_faces());
  for (auto f : surface_mesh.faces()) {
    std::array<uint32_t, 3> face{};
    int corner = 0;
    for (auto v : CGAL::vertices_around_face(surface_mesh.halfedge(f), surface_mesh)) {
      if (corner < 3) face[corner] = static_cast<uint32_t>(v.idx());
      ++corner;
    }
    if (corner == 3) mesh.faces.push_back(face);
  }
  return mesh;
}

}  // namespace sdmvs::geometry_internal
