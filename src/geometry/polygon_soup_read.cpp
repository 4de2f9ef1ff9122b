// CGAL::IO::read_polygon_soup behind ReadMesh (PLY, OBJ, OFF; one CGAL unit).
#include <CGAL/Simple_cartesian.h>
#include <CGAL/IO/polygon_soup_io.h>

#include <filesystem>

#include "geometry/cgal_steps.h"
#include "sdmvs/core/error.h"

namespace sdmvs::geometry_internal {

Mesh ReadPolygonSoup(const std::string& path) {
  using Point = CGAL::Simple_cartesian<double>::Point_3;
  Require(std::filesystem::is_regular_file(path), "cannot read mesh '" + path + "': no such file");
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  bool ok = false;
  try {
    ok = CGAL::IO::read_polygon_soup(path, points, polygons, CGAL::parameters::verbose(false));
  } catch (const std::exception& e) {
    throw Error("cannot read mesh '" + path + "': " + e.what());
  }
  Require(ok, "cannot read mesh '" + path + "': not a valid PLY / OBJ / OFF polygon file");
  Mesh mesh;
  mesh.vertices.reserve(points.size());
  for (const Point& p : points) {
    mesh.vertices.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                               static_cast<float>(p.z()));
  }
  for (size_t f = 0; f < polygons.size(); ++f) {
    const auto& polygon = polygons[f];
    for (size_t corner : polygon) {
      Require(corner < points.size(), "cannot read mesh '" + path + "': face " + std::to_string(f) +
                                          " uses vertex " + std::to_string(corner) + " of " +
                                          std::to_string(points.size()));
    }
    for (size_t i = 2; i < polygon.size(); ++i) {
      mesh.faces.push_back({static_cast<uint32_t>(polygon[0]), static_cast<uint32_t>(polygon[i - 1]),
                            static_cast<uint32_t>(polygon[i])});
    }
  }
  return mesh;
}

}  // namespace sdmvs::geometry_internal
