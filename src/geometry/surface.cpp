#include "sdmvs/geometry/surface.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>

#include "geometry/cgal_steps.h"
#include "geometry/point_kd_tree.h"
#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

using Clock = std::chrono::steady_clock;
namespace gi = geometry_internal;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Drops vertices no face uses and renumbers the faces.
void RemoveUnusedVertices(Mesh* mesh) {
  constexpr uint32_t kUnused = UINT32_MAX;
  std::vector<uint32_t> remap(mesh->vertices.size(), kUnused);
  for (const auto& face : mesh->faces) {
    for (uint32_t v : face) remap[v] = 0;
  }
  std::vector<Eigen::Vector3f> vertices;
  for (size_t v = 0; v < mesh->vertices.size(); ++v) {
    if (remap[v] == kUnused) continue;
    remap[v] = static_cast<uint32_t>(vertices.size());
    vertices.push_back(mesh->vertices[v]);
  }
  for (auto& face : mesh->faces) {
    for (uint32_t& v : face) v = remap[v];
  }
  mesh->vertices = std::move(vertices);
}

// The surface mesher's output order follows memory addresses (it walks sets of cell handles),
// so the same cloud can come out numbered differently. Sorting vertices by position and
// faces by index (each rotated, orientation kept, to start at its smallest index) makes the
// result, and the file written from it, identical on every run.
void CanonicalizeOrder(Mesh* mesh) {
  const size_t n = mesh->vertices.size();
  std::vector<uint32_t> order(n);
  for (uint32_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const Eigen::Vector3f& p = mesh->vertices[a];
    const Eigen::Vector3f& q = mesh->vertices[b];
    return std::lexicographical_compare(p.data(), p.data() + 3, q.data(), q.data() + 3);
  });
  std::vector<uint32_t> rank(n);
  std::vector<Eigen::Vector3f> vertices(n);
  for (uint32_t r = 0; r < n; ++r) {
    rank[order[r]] = r;
    vertices[r] = mesh->vertices[order[r]];
  }
  for (auto& face : mesh->faces) {
    for (uint32_t& v : face) v = rank[v];
    while (face[0] > face[1] || face[0] > face[2]) face = {face[1], face[2], face[0]};
  }
  std::sort(mesh->faces.begin(), mesh->faces.end());
  mesh->vertices = std::move(vertices);
}

}  // namespace

void MeshOptions::Check() const {
  Require(method == "poisson" || method == "scale_space" || method == "advancing_front",
          "--Mesh.method must be one of poisson, scale_space, advancing_front; got '" + method + "'");
  Require(std::isfinite(trim_distance) && trim_distance >= 0,
          "--Mesh.trim_distance must be >= 0 (0 = no trimming), got " + std::to_string(trim_distance));
  Require(spacing_neighbors >= 1 && spacing_neighbors <= 100,
          "--Mesh.spacing_neighbors must be in 1..100, got " + std::to_string(spacing_neighbors));
  // The surface mesher terminates for angle bounds up to 30 degrees.
  Require(std::isfinite(poisson_angle) && poisson_angle > 0 && poisson_angle <= 30,
          "--Mesh.poisson_angle must be in (0, 30] degrees, got " + std::to_string(poisson_angle));
  Require(std::isfinite(poisson_radius) && poisson_radius > 0,
          "--Mesh.poisson_radius must be > 0, got " + std::to_string(poisson_radius));
  Require(std::isfinite(poisson_distance) && poisson_distance > 0,
          "--Mesh.poisson_distance must be > 0, got " + std::to_string(poisson_distance));
  Require(scale_iterations >= 0 && scale_iterations <= 100,
          "--Mesh.scale_iterations must be in 0..100, got " + std::to_string(scale_iterations));
  Require(scale_neighbors >= 3 && scale_neighbors <= 1000,
          "--Mesh.scale_neighbors must be in 3..1000, got " + std::to_string(scale_neighbors));
  Require(scale_samples >= 10, "--Mesh.scale_samples must be >= 10, got " + std::to_string(scale_samples));
  Require(std::isfinite(front_radius_ratio_bound) && front_radius_ratio_bound > 0,
          "--Mesh.front_radius_ratio_bound must be > 0, got " + std::to_string(front_radius_ratio_bound));
  Require(std::isfinite(front_beta) && front_beta > 0 && front_beta < M_PI,
          "--Mesh.front_beta must be in (0, pi) radians, got " + std::to_string(front_beta));
}

void MeshOptions::Print() const {
  std::cout << "MeshOptions:\n"
            << "  method = " << method << "\n"
            << "  trim_distance = " << trim_distance << "\n"
            << "  spacing_neighbors = " << spacing_neighbors << "\n"
            << "  poisson_angle = " << poisson_angle << "\n"
            << "  poisson_radius = " << poisson_radius << "\n"
            << "  poisson_distance = " << poisson_distance << "\n"
            << "  scale_iterations = " << scale_iterations << "\n"
            << "  scale_neighbors = " << scale_neighbors << "\n"
            << "  scale_samples = " << scale_samples << "\n"
            << "  scale_separate_shells = " << (scale_separate_shells ? "true" : "false") << "\n"
            << "  scale_force_manifold = " << (scale_force_manifold ? "true" : "false") << "\n"
            << "  front_radius_ratio_bound = " << front_radius_ratio_bound << "\n"
            << "  front_beta = " << front_beta << "\n";
}

void MeshReport::Print() const {
  std::cout << "Mesh (" << method << "): " << input_points << " points, average spacing "
            << average_spacing << "; " << faces_before_trim << " faces, " << faces
            << " after trimming, " << vertices << " vertices; reconstruction " << std::fixed
            << std::setprecision(2) << reconstruct_seconds << " s, trimming " << trim_seconds
            << " s, total " << seconds << " s\n";
  std::cout.unsetf(std::ios::floatfield);
  std::cout << std::setprecision(6);
}

double AverageSpacing(const std::vector<Eigen::Vector3f>& points, int k) {
  Require(k >= 1 && points.size() > static_cast<size_t>(k),
          "average spacing needs more than " + std::to_string(k) + " points, got " +
              std::to_string(points.size()));
  gi::PointKdTree tree(points);
  std::vector<uint32_t> indices;
  std::vector<float> distances;
  double sum = 0;
  size_t count = 0;
  for (const Eigen::Vector3f& p : points) {
    // The first neighbour is the point itself (or a duplicate of it).
    tree.Knn(p, static_cast<size_t>(k) + 1, &indices, &distances);
    for (size_t j = 1; j < distances.size(); ++j) {
      sum += std::sqrt(static_cast<double>(distances[j]));
      ++count;
    }
  }
  return count > 0 ? sum / static_cast<double>(count) : 0.0;
}

Mesh ReconstructSurface(const PointCloud& cloud, const MeshOptions& options, double average_spacing) {
  options.Check();
  Require(std::isfinite(average_spacing) && average_spacing > 0,
          "surface reconstruction needs a positive average spacing, got " +
              std::to_string(average_spacing) + " (all points identical?)");
  if (options.method == "poisson") {
    Require(cloud.normals.size() == cloud.points.size(),
            "Poisson reconstruction needs oriented normals and the cloud has none: run "
            "`sdmvs clean` (it estimates them) or use --Mesh.method scale_space|advancing_front");
    std::vector<Eigen::Vector3f> points;
    std::vector<Eigen::Vector3f> normals;
    points.reserve(cloud.points.size());
    normals.reserve(cloud.points.size());
    for (size_t i = 0; i < cloud.points.size(); ++i) {
      const Eigen::Vector3f& n = cloud.normals[i];
      if (!n.allFinite() || n.squaredNorm() < 0.25f) continue;  // 0 = no normal
      points.push_back(cloud.points[i]);
      normals.push_back(n.normalized());
    }
    Mesh mesh = gi::PoissonSurface(points, normals, average_spacing, options.poisson_angle,
                                   options.poisson_radius, options.poisson_distance);
    CanonicalizeOrder(&mesh);
    return mesh;
  }
  if (options.method == "scale_space") {
    return gi::ScaleSpaceSurface(cloud.points, options.scale_iterations, options.scale_neighbors,
                                 options.scale_samples, options.scale_separate_shells,
                                 options.scale_force_manifold);
  }
  return gi::AdvancingFrontSurface(cloud.points, options.front_radius_ratio_bound, options.front_beta);
}

namespace {

// Keeps the faces whose corners and centroid all pass `near(query, nearest point, squared
// distance)`; then drops unused vertices.
template <typename Near>
size_t TrimFaces(Mesh* mesh, const std::vector<Eigen::Vector3f>& points, Near near) {
  const size_t before = mesh->faces.size();
  for (const auto& face : mesh->faces) {
    for (uint32_t v : face) {
      Require(v < mesh->vertices.size(), "mesh face uses vertex " + std::to_string(v) + " of " +
                                             std::to_string(mesh->vertices.size()));
    }
  }
  if (points.empty()) {
    mesh->faces.clear();
  } else {
    gi::PointKdTree tree(points);
    auto is_near = [&](const Eigen::Vector3f& q) {
      double sq = 0;
      const uint32_t nearest = tree.Nearest(q, &sq);
      return near(nearest, sq);
    };
    std::vector<int8_t> vertex_near(mesh->vertices.size(), -1);  // -1 = not computed yet
    std::vector<std::array<uint32_t, 3>> kept;
    kept.reserve(before);
    for (const auto& face : mesh->faces) {
      bool keep = true;
      for (uint32_t v : face) {
        if (vertex_near[v] < 0) vertex_near[v] = is_near(mesh->vertices[v]) ? 1 : 0;
        keep = keep && vertex_near[v] == 1;
      }
      if (keep) {
        keep = is_near((mesh->vertices[face[0]] + mesh->vertices[face[1]] + mesh->vertices[face[2]]) / 3.0f);
      }
      if (keep) kept.push_back(face);
    }
    mesh->faces = std::move(kept);
  }
  RemoveUnusedVertices(mesh);
  return before - mesh->faces.size();
}

}  // namespace

std::vector<float> LocalSpacing(const std::vector<Eigen::Vector3f>& points, int k) {
  Require(k >= 1 && points.size() > static_cast<size_t>(k),
          "local spacing needs more than " + std::to_string(k) + " points, got " +
              std::to_string(points.size()));
  gi::PointKdTree tree(points);
  std::vector<uint32_t> indices;
  std::vector<float> distances;
  std::vector<float> spacing(points.size(), 0.0f);
  for (size_t i = 0; i < points.size(); ++i) {
    tree.Knn(points[i], static_cast<size_t>(k) + 1, &indices, &distances);
    double sum = 0;
    for (size_t j = 1; j < distances.size(); ++j) sum += std::sqrt(static_cast<double>(distances[j]));
    spacing[i] = distances.size() > 1 ? static_cast<float>(sum / (distances.size() - 1)) : 0.0f;
  }
  return spacing;
}

size_t TrimMesh(Mesh* mesh, const std::vector<Eigen::Vector3f>& points, double max_distance) {
  const double max_sq = max_distance * max_distance;
  return TrimFaces(mesh, points, [&](uint32_t, double sq) { return sq <= max_sq; });
}

size_t TrimMeshLocal(Mesh* mesh, const std::vector<Eigen::Vector3f>& points,
                     const std::vector<float>& local_spacing, double factor) {
  Require(local_spacing.size() == points.size(),
          "TrimMeshLocal: " + std::to_string(local_spacing.size()) + " spacings for " +
              std::to_string(points.size()) + " points");
  return TrimFaces(mesh, points, [&](uint32_t nearest, double sq) {
    const double limit = factor * local_spacing[nearest];
    return sq <= limit * limit;
  });
}

MeshReport RunMeshing(const std::string& input_ply, const std::string& output_path,
                      const MeshOptions& options) {
  options.Check();
  const Clock::time_point start = Clock::now();
  const PointCloud cloud = ReadPly(input_ply);
  Require(cloud.points.size() > static_cast<size_t>(options.spacing_neighbors),
          "cannot mesh '" + input_ply + "': it has only " + std::to_string(cloud.points.size()) +
              " points");
  MeshReport report;
  report.method = options.method;
  report.input_points = cloud.points.size();
  report.average_spacing = AverageSpacing(cloud.points, options.spacing_neighbors);

  const Clock::time_point reconstruct_start = Clock::now();
  Mesh mesh = ReconstructSurface(cloud, options, report.average_spacing);
  report.reconstruct_seconds = SecondsSince(reconstruct_start);
  report.faces_before_trim = mesh.faces.size();

  const Clock::time_point trim_start = Clock::now();
  if (options.trim_distance > 0) {
    TrimMeshLocal(&mesh, cloud.points, LocalSpacing(cloud.points, options.spacing_neighbors),
                  options.trim_distance);
  } else {
    RemoveUnusedVertices(&mesh);
  }
  report.trim_seconds = SecondsSince(trim_start);
  report.vertices = mesh.vertices.size();
  report.faces = mesh.faces.size();

  WriteMesh(output_path, mesh);
  report.path = output_path;
  report.seconds = SecondsSince(start);
  report.Print();
  std::cout << "Wrote " << output_path << "\n";
  return report;
}

}  // namespace sdmvs
