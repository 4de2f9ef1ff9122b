#include "sdmvs/geometry/mesh_steps.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

#include "geometry/point_kd_tree.h"

namespace sdmvs {
namespace {

namespace gi = geometry_internal;

// Accumulates the points of one group (a position, a voxel) into their mean.
struct PointSum {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  Eigen::Vector3d color = Eigen::Vector3d::Zero();
  size_t count = 0;

  void Add(const PointCloud& cloud, size_t i) {
    point += cloud.points[i].cast<double>();
    if (!cloud.normals.empty()) normal += cloud.normals[i].cast<double>();
    if (!cloud.colors.empty()) {
      color += Eigen::Vector3d(cloud.colors[i][0], cloud.colors[i][1], cloud.colors[i][2]);
    }
    ++count;
  }
  // Appends the mean to `out`; a normal sum that cancels (two sides of a thin wall in one
  // voxel) keeps the first point's normal.
  void AppendTo(PointCloud* out, const PointCloud& cloud, size_t first) const {
    out->points.push_back((point / static_cast<double>(count)).cast<float>());
    if (!cloud.normals.empty()) {
      out->normals.push_back(normal.norm() > 1e-6 ? normal.normalized().cast<float>()
                                                  : cloud.normals[first]);
    }
    if (!cloud.colors.empty()) {
      const Eigen::Vector3d c = color / static_cast<double>(count);
      out->colors.push_back({static_cast<uint8_t>(std::lround(c[0])), static_cast<uint8_t>(std::lround(c[1])),
                             static_cast<uint8_t>(std::lround(c[2]))});
    }
  }
};

// Groups the points by key(i) (sorted, ties by index) and appends each group's mean to a new
// cloud, in key order.
template <typename Key>
PointCloud MergeGroups(const PointCloud& cloud, const std::vector<size_t>& indices, Key key) {
  std::vector<size_t> order = indices;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return key(a) < key(b); });
  PointCloud out;
  for (size_t begin = 0; begin < order.size();) {
    size_t end = begin;
    PointSum sum;
    while (end < order.size() && !(key(order[begin]) < key(order[end]))) sum.Add(cloud, order[end++]);
    sum.AppendTo(&out, cloud, order[begin]);
    begin = end;
  }
  return out;
}

using Cell = std::array<int64_t, 3>;

Cell CellOf(const Eigen::Vector3f& p, const Eigen::Vector3d& origin, double cell) {
  const Eigen::Vector3d q = (p.cast<double>() - origin) / cell;
  return {static_cast<int64_t>(std::floor(q.x())), static_cast<int64_t>(std::floor(q.y())),
          static_cast<int64_t>(std::floor(q.z()))};
}

size_t OccupiedCells(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3d& origin,
                     double cell) {
  std::vector<Cell> cells;
  cells.reserve(points.size());
  for (const Eigen::Vector3f& p : points) cells.push_back(CellOf(p, origin, cell));
  std::sort(cells.begin(), cells.end());
  return static_cast<size_t>(std::unique(cells.begin(), cells.end()) - cells.begin());
}

// Union-find over vertex indices.
uint32_t Root(std::vector<uint32_t>* parent, uint32_t v) {
  while ((*parent)[v] != v) {
    (*parent)[v] = (*parent)[(*parent)[v]];
    v = (*parent)[v];
  }
  return v;
}

double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // The closest point by regions (Ericson, Real-Time Collision Detection, 5.1.5).
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  }
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

}  // namespace

PointCloud UsablePoints(const PointCloud& cloud, bool need_normals, size_t* unusable,
                        size_t* duplicates) {
  const bool normals = cloud.normals.size() == cloud.points.size();
  std::vector<size_t> keep;
  keep.reserve(cloud.points.size());
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    if (!cloud.points[i].allFinite()) continue;
    if (need_normals && (!normals || !cloud.normals[i].allFinite() || cloud.normals[i].squaredNorm() < 0.25f)) {
      continue;
    }
    keep.push_back(i);
  }
  PointCloud source;
  source.points = cloud.points;
  if (normals) {
    source.normals = cloud.normals;
    for (Eigen::Vector3f& n : source.normals) {
      if (n.allFinite() && n.squaredNorm() >= 0.25f) n.normalize();
    }
  }
  if (cloud.colors.size() == cloud.points.size()) source.colors = cloud.colors;
  const auto position = [&](size_t i) {
    const Eigen::Vector3f& p = source.points[i];
    return std::array<float, 3>{p.x(), p.y(), p.z()};
  };
  PointCloud usable = MergeGroups(source, keep, position);
  if (unusable != nullptr) *unusable = cloud.points.size() - keep.size();
  if (duplicates != nullptr) *duplicates = keep.size() - usable.points.size();
  return usable;
}

PointCloud ThinToBudget(const PointCloud& cloud, size_t max_points, double* cell) {
  *cell = 0;
  if (max_points == 0 || cloud.points.size() <= max_points) return cloud;
  Eigen::Vector3d lo = cloud.points[0].cast<double>(), hi = lo;
  for (const Eigen::Vector3f& p : cloud.points) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  // The cell count falls as the cell grows: bracket max_points between a cell that leaves too
  // many and one that fits, then bisect (in log scale) to within 1 %.
  const double extent = std::max((hi - lo).maxCoeff(), 1e-30);
  double fits = extent, too_fine = extent / std::sqrt(static_cast<double>(max_points));
  while (OccupiedCells(cloud.points, lo, too_fine) <= max_points && too_fine > extent * 1e-9) {
    fits = too_fine;
    too_fine *= 0.5;
  }
  for (int step = 0; step < 40 && fits > too_fine * 1.01; ++step) {
    const double middle = std::sqrt(fits * too_fine);
    (OccupiedCells(cloud.points, lo, middle) <= max_points ? fits : too_fine) = middle;
  }
  const double size = fits;
  *cell = size;
  std::vector<size_t> all(cloud.points.size());
  std::iota(all.begin(), all.end(), size_t{0});
  const std::vector<Eigen::Vector3f>& points = cloud.points;
  return MergeGroups(cloud, all, [&](size_t i) { return CellOf(points[i], lo, size); });
}

void RemoveUnusedVertices(Mesh* mesh) {
  constexpr uint32_t kUnused = UINT32_MAX;
  std::vector<uint32_t> remap(mesh->vertices.size(), kUnused);
  for (const auto& face : mesh->faces) {
    for (uint32_t v : face) remap[v] = 0;
  }
  Mesh out;
  for (size_t v = 0; v < mesh->vertices.size(); ++v) {
    if (remap[v] == kUnused) continue;
    remap[v] = static_cast<uint32_t>(out.vertices.size());
    out.vertices.push_back(mesh->vertices[v]);
    if (!mesh->normals.empty()) out.normals.push_back(mesh->normals[v]);
    if (!mesh->colors.empty()) out.colors.push_back(mesh->colors[v]);
  }
  for (auto& face : mesh->faces) {
    for (uint32_t& v : face) v = remap[v];
  }
  mesh->vertices = std::move(out.vertices);
  mesh->normals = std::move(out.normals);
  mesh->colors = std::move(out.colors);
}

size_t RemoveSmallComponents(Mesh* mesh, const std::vector<Eigen::Vector3f>& points,
                             double min_share, double reach) {
  if (min_share <= 0 || mesh->faces.empty() || points.empty()) return 0;
  const uint32_t n = static_cast<uint32_t>(mesh->vertices.size());
  std::vector<uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  for (const auto& f : mesh->faces) {
    const uint32_t a = Root(&parent, f[0]);
    for (int k = 1; k < 3; ++k) {
      const uint32_t b = Root(&parent, f[k]);
      if (a != b) parent[b] = a;
    }
  }
  std::vector<size_t> support(n, 0);
  const gi::PointKdTree tree(mesh->vertices);
  const double reach_sq = reach * reach;
  for (const Eigen::Vector3f& p : points) {
    double sq = 0;
    const uint32_t nearest = tree.Nearest(p, &sq);
    if (sq <= reach_sq) ++support[Root(&parent, nearest)];
  }
  const double needed = min_share * static_cast<double>(points.size());
  std::vector<uint8_t> is_root(n, 0);
  for (const auto& f : mesh->faces) is_root[Root(&parent, f[0])] = 1;
  size_t removed = 0;
  for (uint32_t v = 0; v < n; ++v) removed += is_root[v] && static_cast<double>(support[v]) < needed;
  if (removed == 0) return 0;
  std::vector<std::array<uint32_t, 3>> kept;
  kept.reserve(mesh->faces.size());
  for (const auto& f : mesh->faces) {
    if (static_cast<double>(support[Root(&parent, f[0])]) >= needed) kept.push_back(f);
  }
  mesh->faces = std::move(kept);
  RemoveUnusedVertices(mesh);
  return removed;
}

void ComputeVertexNormals(Mesh* mesh) {
  std::vector<Eigen::Vector3d> sums(mesh->vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& f : mesh->faces) {
    const Eigen::Vector3d a = mesh->vertices[f[0]].cast<double>();
    const Eigen::Vector3d b = mesh->vertices[f[1]].cast<double>();
    const Eigen::Vector3d c = mesh->vertices[f[2]].cast<double>();
    const Eigen::Vector3d weighted = (b - a).cross(c - a);  // length = 2 * area
    for (uint32_t v : f) sums[v] += weighted;
  }
  mesh->normals.resize(mesh->vertices.size());
  for (size_t v = 0; v < sums.size(); ++v) {
    const double length = sums[v].norm();
    mesh->normals[v] = length > 0 ? (sums[v] / length).cast<float>() : Eigen::Vector3f(0, 0, 1);
  }
}

void TransferVertexColors(Mesh* mesh, const PointCloud& cloud) {
  mesh->colors.clear();
  if (cloud.colors.size() != cloud.points.size() || cloud.points.empty()) return;
  constexpr size_t kNeighbors = 4;
  const gi::PointKdTree tree(cloud.points);
  std::vector<uint32_t> indices;
  std::vector<float> distances;
  mesh->colors.reserve(mesh->vertices.size());
  for (const Eigen::Vector3f& v : mesh->vertices) {
    tree.Knn(v, kNeighbors, &indices, &distances);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (uint32_t i : indices) sum += Eigen::Vector3d(cloud.colors[i][0], cloud.colors[i][1], cloud.colors[i][2]);
    sum /= static_cast<double>(indices.size());
    mesh->colors.push_back({static_cast<uint8_t>(std::lround(sum[0])), static_cast<uint8_t>(std::lround(sum[1])),
                            static_cast<uint8_t>(std::lround(sum[2]))});
  }
}

double CoveredShare(const Mesh& mesh, const std::vector<Eigen::Vector3f>& points,
                    double max_distance) {
  if (mesh.faces.empty() || points.empty()) return 0;
  std::vector<std::vector<uint32_t>> faces_of(mesh.vertices.size());
  for (uint32_t f = 0; f < mesh.faces.size(); ++f) {
    for (uint32_t v : mesh.faces[f]) faces_of[v].push_back(f);
  }
  const gi::PointKdTree tree(mesh.vertices);
  size_t covered = 0;
  for (const Eigen::Vector3f& p : points) {
    const uint32_t nearest = tree.Nearest(p, nullptr);
    double best = (mesh.vertices[nearest] - p).norm();
    for (uint32_t f : faces_of[nearest]) {
      const auto& face = mesh.faces[f];
      best = std::min(best, PointTriangleDistance(p.cast<double>(), mesh.vertices[face[0]].cast<double>(),
                                                  mesh.vertices[face[1]].cast<double>(),
                                                  mesh.vertices[face[2]].cast<double>()));
    }
    covered += best <= max_distance;
  }
  return static_cast<double>(covered) / static_cast<double>(points.size());
}

}  // namespace sdmvs
