#include "sdmvs/geometry/surface.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>

#include "geometry/cgal_steps.h"
#include "geometry/point_kd_tree.h"
#include "sdmvs/core/error.h"
#include "sdmvs/geometry/mesh_steps.h"

namespace sdmvs {
namespace {

using Clock = std::chrono::steady_clock;
namespace gi = geometry_internal;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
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
  Require(max_points == 0 || max_points >= 100,
          "--Mesh.max_points must be 0 (all points) or >= 100, got " + std::to_string(max_points));
  Require(std::isfinite(min_component) && min_component >= 0 && min_component < 1,
          "--Mesh.min_component must be in [0, 1), got " + std::to_string(min_component));
  Require(std::isfinite(poisson_growth) && poisson_growth >= 0 && poisson_growth <= 2,
          "--Mesh.poisson_growth must be in [0, 2] (0 = uniform), got " + std::to_string(poisson_growth));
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
  std::cout << "MeshOptions:\n";
  VisitMeshOptions(*this, [](const char* name, const auto& value, const char*) {
    std::cout << "  " << name << " = " << DigestValue(value) << "\n";
  });
}

void MeshReport::Print() const {
  std::cout << "Mesh (" << method << "): " << input_points << " points";
  if (unusable_points > 0) std::cout << ", " << unusable_points << " unusable";
  if (duplicate_points > 0) std::cout << ", " << duplicate_points << " duplicates merged";
  if (isolated_points > 0) std::cout << ", " << isolated_points << " isolated left out";
  if (voxel > 0) std::cout << ", thinned to " << meshed_points << " (voxel " << voxel << ")";
  std::cout << ", spacing " << spacing << "; " << faces_before_trim << " faces, "
            << trimmed_faces << " trimmed";
  if (removed_components > 0) {
    std::cout << ", " << removed_components << " small pieces (" << removed_component_faces
              << " faces) removed";
  }
  std::cout << ": " << faces << " faces, " << vertices << " vertices, " << std::fixed
            << std::setprecision(1) << 100.0 * covered_share
            << " % of the points within 2 spacings of the surface; reconstruction "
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
                                   options.poisson_radius, options.poisson_distance,
                                   options.poisson_growth);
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

double MedianSpacing(const std::vector<Eigen::Vector3f>& points, int k) {
  std::vector<float> spacing = LocalSpacing(points, k);
  const auto middle = spacing.begin() + static_cast<std::ptrdiff_t>(spacing.size() / 2);
  std::nth_element(spacing.begin(), middle, spacing.end());
  return *middle;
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

DigestRecord MeshRecord(const std::string& input_ply, const MeshOptions& options) {
  DigestRecord record = DigestRecord::ForOutput("mesh");
  record.Add("input", InputDigest(input_ply));
  record.AddOptions("Mesh", options, [](const auto& o, auto&& visit) { VisitMeshOptions(o, visit); });
  return record;
}

MeshReport RunMeshing(const std::string& input_ply, const std::string& output_path,
                      const MeshOptions& options) {
  options.Check();
  const Clock::time_point start = Clock::now();
  const PointCloud cloud = ReadPly(input_ply);
  const DigestRecord record = MeshRecord(input_ply, options);
  RemoveDigestRecord(output_path);
  MeshReport report;
  report.method = options.method;
  report.input_points = cloud.points.size();
  const PointCloud usable = UsablePoints(cloud, options.method == "poisson", &report.unusable_points,
                                         &report.duplicate_points);
  Require(usable.points.size() > static_cast<size_t>(options.spacing_neighbors),
          "cannot mesh '" + input_ply + "': it has only " + std::to_string(usable.points.size()) +
              " usable points" +
              (report.unusable_points > 0 ? " (the others lack a finite position or a normal)" : ""));
  PointCloud meshed = ThinToBudget(usable, static_cast<size_t>(options.max_points), &report.voxel);
  Require(meshed.points.size() > static_cast<size_t>(options.spacing_neighbors),
          "cannot mesh '" + input_ply + "': " + std::to_string(meshed.points.size()) +
              " points are left after thinning to --Mesh.max_points");
  report.spacing = MedianSpacing(meshed.points, options.spacing_neighbors);
  // A point whose neighbours are all more than kIsolated spacings away supports no surface. Left
  // in, such strays give Poisson's global function small closed surfaces of their own and bend
  // its zero set away from the cloud (measured: 50 stray points around a 100 x 100 grid left
  // 30 to 45 % of the grid uncovered).
  constexpr double kIsolated = 10;
  const std::vector<float> local = LocalSpacing(meshed.points, options.spacing_neighbors);
  std::vector<uint8_t> keep(local.size());
  for (size_t i = 0; i < local.size(); ++i) keep[i] = local[i] <= kIsolated * report.spacing;
  KeepPoints(&meshed, keep);
  report.isolated_points = local.size() - meshed.points.size();
  report.meshed_points = meshed.points.size();
  Require(meshed.points.size() > static_cast<size_t>(options.spacing_neighbors),
          "cannot mesh '" + input_ply + "': only " + std::to_string(meshed.points.size()) +
              " points are not isolated");

  const Clock::time_point reconstruct_start = Clock::now();
  Mesh mesh;
  try {
    mesh = ReconstructSurface(meshed, options, report.spacing);
  } catch (const std::exception& e) {
    // Error, or what CGAL throws (its messages span lines; the Poisson unit shortens its own).
    std::string why = e.what();
    std::replace(why.begin(), why.end(), '\n', ' ');
    throw Error("cannot mesh '" + input_ply + "' with --Mesh.method " + options.method + ": " +
                why + "; the cloud is complete: try another --Mesh.method (poisson, "
                "scale_space, advancing_front), or --mesh false to stop before meshing");
  }
  report.reconstruct_seconds = SecondsSince(reconstruct_start);
  report.faces_before_trim = mesh.faces.size();

  const Clock::time_point trim_start = Clock::now();
  if (options.trim_distance > 0) {
    report.trimmed_faces = TrimMeshLocal(
        &mesh, meshed.points, LocalSpacing(meshed.points, options.spacing_neighbors),
        options.trim_distance);
  } else {
    RemoveUnusedVertices(&mesh);
  }
  const size_t before_components = mesh.faces.size();
  // Support within 4 spacings: beyond the reach of the mesher's triangles (poisson_radius 3).
  report.removed_components =
      RemoveSmallComponents(&mesh, meshed.points, options.min_component, 4.0 * report.spacing);
  report.removed_component_faces = before_components - mesh.faces.size();
  report.trim_seconds = SecondsSince(trim_start);
  ComputeVertexNormals(&mesh);
  TransferVertexColors(&mesh, usable);
  report.covered_share = CoveredShare(mesh, meshed.points, 2.0 * report.spacing);
  report.vertices = mesh.vertices.size();
  report.faces = mesh.faces.size();

  WriteMesh(output_path, mesh);
  WriteDigestRecord(output_path, record);
  report.digest = record.Digest();
  report.path = output_path;
  report.seconds = SecondsSince(start);
  report.Print();
  std::cout << "Wrote " << output_path << "\n";
  return report;
}

}  // namespace sdmvs
