// CGAL Poisson surface reconstruction (Kazhdan et al. 2006 as implemented by CGAL's
// Poisson_reconstruction_function + surface mesher) behind ReconstructSurface.
//
// The implicit function's zero set is a closed surface. Around a cloud that covers part of a
// scene (a facade, a table top seen from one side) most of that surface is invented: it closes
// the shape far from any point, and trimming removes it afterwards. Meshed at the cloud's
// resolution, the invented part took most of the time and memory (Art: 8 minutes and 4 GB,
// then 82 % of the faces trimmed on a facade). So the size bounds of the surface mesher grow
// with the distance to the nearest input point (SizeField): near the cloud the triangles follow
// --Mesh.poisson_radius / poisson_distance, and a triangle whose centre lies d away from every
// point may be up to growth * d large, which keeps it clear of the points.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Poisson_implicit_surface_3.h>
#include <CGAL/Poisson_reconstruction_function.h>
#include <CGAL/Random.h>
#include <CGAL/Surface_mesh_complex_2_in_triangulation_3.h>
#include <CGAL/Surface_mesh_default_triangulation_3.h>
#include <CGAL/Surface_mesher/Standard_criteria.h>
#include <CGAL/make_surface_mesh.h>
#include <CGAL/property_map.h>

#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <string>
#include <utility>

#include "geometry/cgal_steps.h"
#include "geometry/point_kd_tree.h"
#include "sdmvs/core/error.h"

namespace sdmvs::geometry_internal {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Triangulation =
    CGAL::Surface_mesher::Surface_mesh_default_triangulation_3_generator<Kernel>::Type;
using Facet = Triangulation::Facet;
using Criterion = CGAL::Surface_mesher::Refine_criterion<Triangulation>;
using Quality = Criterion::Quality;

// The scale of the size bounds at a point: 1 within `reach` of the cloud, growing as
// growth * d / reach with the distance d to the nearest point beyond.
class SizeField {
 public:
  SizeField(const std::vector<Eigen::Vector3f>& points, double reach, double growth)
      : tree_(points), reach_(reach), growth_(growth) {}

  double Scale(const Point& p) const {
    if (growth_ <= 0) return 1.0;
    double sq = 0;
    tree_.Nearest(Eigen::Vector3f(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                  static_cast<float>(p.z())),
                  &sq);
    return std::max(1.0, growth_ * std::sqrt(sq) / reach_);
  }

 private:
  PointKdTree tree_;
  double reach_;
  double growth_;
};

Point Corner(const Facet& f, int k) { return f.first->vertex((f.second + k) & 3)->point(); }

// CGAL's Uniform_size_criterion (radius of the surface Delaunay ball) with the bound scaled by
// the size field at the ball's centre.
class RadiusCriterion : public Criterion {
 public:
  RadiusCriterion(double bound, const SizeField& field) : bound_(bound), field_(field) {}
  bool is_bad(const Facet& f, Quality& q) const override {
    const Point center = f.first->get_facet_surface_center(f.second);
    const double limit = bound_ * field_.Scale(center);
    q = limit * limit / CGAL::to_double(CGAL::squared_distance(Corner(f, 1), center));
    return q < 1;
  }

 private:
  double bound_;
  const SizeField& field_;
};

// CGAL's Curvature_size_criterion (distance from the facet's circumcentre to the surface)
// with the bound scaled the same way.
class DistanceCriterion : public Criterion {
 public:
  DistanceCriterion(double bound, const SizeField& field) : bound_(bound), field_(field) {}
  bool is_bad(const Facet& f, Quality& q) const override {
    const Point center = f.first->get_facet_surface_center(f.second);
    const Point circumcenter = CGAL::circumcenter(Corner(f, 1), Corner(f, 2), Corner(f, 3));
    const double sq = CGAL::to_double(CGAL::squared_distance(circumcenter, center));
    const double limit = bound_ * field_.Scale(center);
    q = sq == 0 ? 1.0 : limit * limit / sq;
    return q < 1;
  }

 private:
  double bound_;
  const SizeField& field_;
};

// The three criteria as Surface_mesh_default_criteria_3 combines them (the mesher's
// SurfaceMeshFacetsCriteria_3 concept).
class SizedCriteria {
 public:
  using Quality = CGAL::Surface_mesher::Standard_criteria<Criterion>::Quality;

  SizedCriteria(double angle, double radius, double distance, const SizeField& field)
      : angle_(angle), radius_(radius, field), distance_(distance, field) {
    criteria_.set_criteria({&angle_, &radius_, &distance_});
  }
  bool is_bad(const Facet& f, Quality& q) const { return criteria_.is_bad(f, q); }

 private:
  CGAL::Surface_mesher::Aspect_ratio_criterion<Triangulation> angle_;
  RadiusCriterion radius_;
  DistanceCriterion distance_;
  CGAL::Surface_mesher::Standard_criteria<Criterion> criteria_;
};

// The facets of the surface complex as an indexed mesh, each facing the side where the implicit
// function grows (outside: the function is negative inside). Facets are taken one by one rather
// than through CGAL's facets_in_complex_2_to_triangle_mesh, which walks the complex to orient
// it and crashed (SIGSEGV) on the degenerate complex of a nearly flat cloud; vertices are
// numbered in the order facets name them.
template <typename Complex, typename Function>
Mesh ComplexToMesh(const Complex& complex, const Function& function, double probe) {
  Mesh mesh;
  std::map<const void*, uint32_t> index;
  const auto vertex = [&](typename Triangulation::Vertex_handle v) {
    const auto [it, added] = index.emplace(&*v, static_cast<uint32_t>(mesh.vertices.size()));
    if (added) {
      const Point& p = v->point();
      mesh.vertices.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                 static_cast<float>(p.z()));
    }
    return it->second;
  };
  for (auto f = complex.facets_begin(); f != complex.facets_end(); ++f) {
    std::array<uint32_t, 3> face = {vertex(f->first->vertex((f->second + 1) & 3)),
                                    vertex(f->first->vertex((f->second + 2) & 3)),
                                    vertex(f->first->vertex((f->second + 3) & 3))};
    const Eigen::Vector3d a = mesh.vertices[face[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[face[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[face[2]].cast<double>();
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    if (!(normal.norm() > 0)) continue;  // no area, no side
    const Eigen::Vector3d centre = (a + b + c) / 3.0;
    const Eigen::Vector3d step = probe * normal.normalized();
    const auto at = [&](const Eigen::Vector3d& q) {
      return CGAL::to_double(function(Point(q.x(), q.y(), q.z())));
    };
    if (at(centre + step) < at(centre - step)) std::swap(face[1], face[2]);
    mesh.faces.push_back(face);
  }
  return mesh;
}

// The surface mesher meshes the components of the zero set it has a point on, and finds its
// own first points by shooting 20 rays from one inner point: a cloud with stray points gets
// small closed surfaces around those, and the rays could hit them and miss the surface along
// the cloud (measured: a 100 x 100 grid with 50 stray points came out without the grid). So
// points of the zero set near the cloud go in first: where the segment along a point's normal
// (up to `reach` either side) crosses it, for up to kSeeds points spread over the cloud.
template <typename Surface>
void SeedNearThePoints(const Surface& surface, const std::vector<Eigen::Vector3f>& points,
                       const std::vector<Eigen::Vector3f>& normals, double reach,
                       Triangulation* triangulation) {
  constexpr size_t kSeeds = 1000;
  typename Surface::Surface_mesher_traits_3 traits;
  auto intersect = traits.intersect_3_object();
  const size_t stride = std::max<size_t>(1, points.size() / kSeeds);
  for (size_t i = 0; i < points.size(); i += stride) {
    const Eigen::Vector3d p = points[i].cast<double>(), n = normals[i].cast<double>();
    const Eigen::Vector3d a = p - reach * n, b = p + reach * n;
    const CGAL::Object hit = intersect(surface, Kernel::Segment_3(Point(a.x(), a.y(), a.z()),
                                                                  Point(b.x(), b.y(), b.z())));
    if (const Point* q = CGAL::object_cast<Point>(&hit)) triangulation->insert(*q);
  }
}

}  // namespace

Mesh PoissonSurface(const std::vector<Eigen::Vector3f>& points,
                    const std::vector<Eigen::Vector3f>& normals, double spacing, double angle,
                    double radius, double distance, double growth) {
  using Item = std::pair<Point, Kernel::Vector_3>;
  using Function = CGAL::Poisson_reconstruction_function<Kernel>;
  using Complex = CGAL::Surface_mesh_complex_2_in_triangulation_3<Triangulation>;
  using Surface = CGAL::Poisson_implicit_surface_3<Kernel, Function>;

  Require(points.size() == normals.size() && points.size() >= 10,
          "Poisson reconstruction needs at least 10 points with normals, got " +
              std::to_string(points.size()) + " points and " + std::to_string(normals.size()) +
              " normals");
  // A flat cloud (one plane, as fusion makes from exact maps of a planar scene) gives the
  // function's Delaunay triangulation no volume: CGAL's solver crashes on exactly coplanar
  // points, and on points within 1e-6 spacings of a plane the mesher returns a degenerate
  // complex. An offset along each normal of up to 1 % of the spacing (a fixed pattern, far
  // below the surface approximation bound) gives every cloud a volume.
  std::vector<Item> items;
  items.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const uint32_t hash = static_cast<uint32_t>(i) * 2654435761u;
    const double offset = 0.01 * spacing * (static_cast<double>(hash >> 8) / (1 << 24) - 0.5) * 2.0;
    const Eigen::Vector3d p = points[i].cast<double>() + offset * normals[i].cast<double>();
    items.emplace_back(Point(p.x(), p.y(), p.z()),
                       Kernel::Vector_3(normals[i].x(), normals[i].y(), normals[i].z()));
  }

  // CGAL draws from its (thread-local) default generator while building the triangulation and
  // seeding the mesher; reseeding it makes the same cloud give the same mesh on every call.
  CGAL::get_default_random() = CGAL::Random(0);
  try {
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
    const Surface surface(function, Kernel::Sphere_3(inner_point, sphere_radius * sphere_radius),
                          dichotomy_error / sphere_radius);
    // The size bounds hold within radius * spacing of the points (a facet there may touch
    // them) and grow beyond.
    const SizeField field(points, radius * spacing, growth);
    const SizedCriteria criteria(angle, radius * spacing, distance * spacing, field);
    Triangulation triangulation;
    Complex complex(triangulation);
    SeedNearThePoints(surface, points, normals, radius * spacing, &triangulation);
    CGAL::make_surface_mesh(complex, surface, criteria, CGAL::Manifold_with_boundary_tag());
    Require(complex.number_of_facets() > 0,
            "Poisson reconstruction produced no surface (too few or badly oriented points?)");
    return ComplexToMesh(complex, function, 0.1 * spacing);
  } catch (const CGAL::Failure_exception& e) {
    // CGAL's what() spans several lines; its explanation alone says what went wrong.
    std::string why = e.message().empty() ? e.expression() : e.message();
    std::replace(why.begin(), why.end(), '\n', ' ');
    while (!why.empty() && why.back() == ' ') why.pop_back();
    throw Error("CGAL's surface mesher failed (" + why + ")");
  }
}

}  // namespace sdmvs::geometry_internal
