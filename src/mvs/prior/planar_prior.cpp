// BuildPlanarPrior: reliable grid pixels -> Delaunay triangles (cv::Subdiv2D) -> one 3-D plane
// per triangle -> per-pixel prior planes. Everything runs in a fixed order (cells in raster
// order, triangles in Subdiv2D's order, first triangle wins on shared edges), so the same
// first-run maps always give the same prior.
#include "sdmvs/mvs/prior/planar_prior.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <utility>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

struct Intr {
  double fx, fy, cx, cy;
  Eigen::Vector3d Ray(double u, double v) const { return {(u - cx) / fx, (v - cy) / fy, 1.0}; }
};

// Depth along the ray through pixel centre (u, v) of the plane n . X = offset; <= 0 when the
// ray misses it in front of the camera.
double PlaneDepth(const Intr& K, const Eigen::Vector3d& n, double offset, double u, double v) {
  const double denom = n.dot(K.Ray(u, v));
  if (std::abs(denom) < 1e-12) return 0.0;
  return offset / denom;
}

bool Reliable(const PatchMatchOutput& run, const Intr& K, const PlanarPriorOptions& o, int x, int y) {
  const int W = run.depth.width, H = run.depth.height;
  const float depth = run.depth.At(x, y);
  const float cost = run.cost.At(x, y);
  if (!(depth > 0.0f) || !(cost < o.max_vertex_cost)) return false;
  const Eigen::Vector3d n(run.normal.At(x, y, 0), run.normal.At(x, y, 1), run.normal.At(x, y, 2));
  if (!(n.norm() > 0.5)) return false;
  const double offset = n.dot(K.Ray(x + 0.5, y + 0.5) * depth);
  const int s = o.consistency_step;
  const int dx[4] = {s, -s, 0, 0}, dy[4] = {0, 0, s, -s};
  int agree = 0;
  for (int k = 0; k < 4; ++k) {
    const int xx = x + dx[k], yy = y + dy[k];
    if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
    const double dn = run.depth.At(xx, yy);
    const double predicted = PlaneDepth(K, n, offset, xx + 0.5, yy + 0.5);
    if (dn > 0 && predicted > 0 && std::abs(predicted - dn) <= o.max_neighbour_deviation * dn) ++agree;
  }
  return agree >= o.min_consistent_neighbours;
}

}  // namespace

void PlanarPriorOptions::Check() const {
  Require(cell_size >= 1 && cell_size <= 64, "planar prior: cell_size " + std::to_string(cell_size) + " must be in 1..64");
  Require(max_vertex_cost > 0, "planar prior: max_vertex_cost must be positive");
  Require(consistency_step >= 1, "planar prior: consistency_step must be >= 1");
  Require(min_consistent_neighbours >= 0 && min_consistent_neighbours <= 4,
          "planar prior: min_consistent_neighbours must be in 0..4");
  Require(max_neighbour_deviation > 0 && max_vertex_deviation > 0,
          "planar prior: the deviation limits must be positive");
  Require(min_view_cosine >= 0 && min_view_cosine < 1, "planar prior: min_view_cosine must be in [0, 1)");
  Require(max_triangle_side >= 0, "planar prior: max_triangle_side must be >= 0");
  Require(border_spacing >= 0, "planar prior: border_spacing must be >= 0");
}

void PlanarPriorOptions::Print() const {
  std::cout << "[PlanarPrior]\n  cell_size = " << cell_size << "\n  max_vertex_cost = " << max_vertex_cost
            << "\n  consistency_step = " << consistency_step
            << "\n  min_consistent_neighbours = " << min_consistent_neighbours
            << "\n  max_neighbour_deviation = " << max_neighbour_deviation
            << "\n  max_vertex_deviation = " << max_vertex_deviation
            << "\n  min_view_cosine = " << min_view_cosine << "\n  max_triangle_side = " << max_triangle_side
            << "\n  border_spacing = " << border_spacing << "\n";
}

namespace {

// A reliable vertex and its plane (camera frame: n . X = offset), or a border anchor carrying
// the plane of its nearest vertex.
struct PriorVertex {
  Eigen::Vector2i q;
  Eigen::Vector3d n;
  double depth = 0;
  double offset = 0;
  bool real = true;
};

// Border anchors (every o.border_spacing pixels and the corners) where `accept`, each with the
// plane of the nearest of `vertices` (raster distance; ties: the first), skipping anchors on a
// vertex or where that plane misses the ray. They let a textureless area touching the image
// border (outside the reliable pixels' convex hull) be covered; the triangle tests reject
// anchors that disagree with their neighbours' planes.
template <typename Accept>
std::vector<PriorVertex> BorderAnchors(const std::vector<PriorVertex>& vertices, const Intr& K,
                                       int W, int H, int spacing, const Accept& accept) {
  std::vector<PriorVertex> out;
  if (spacing <= 0 || vertices.empty()) return out;
  std::vector<Eigen::Vector2i> anchors;
  for (int x = 0; x < W; x += spacing) {
    anchors.emplace_back(x, 0);
    anchors.emplace_back(x, H - 1);
  }
  for (int y = spacing; y < H; y += spacing) {
    anchors.emplace_back(0, y);
    anchors.emplace_back(W - 1, y);
  }
  anchors.emplace_back(W - 1, 0);
  anchors.emplace_back(W - 1, H - 1);
  std::map<std::pair<int, int>, bool> taken;
  for (const PriorVertex& v : vertices) taken[{v.q.x(), v.q.y()}] = true;
  for (const Eigen::Vector2i& a : anchors) {
    if (taken.count({a.x(), a.y()}) || !accept(a.x(), a.y())) continue;
    size_t nearest = 0;
    int64_t best = -1;
    for (size_t i = 0; i < vertices.size(); ++i) {
      const int64_t dx = vertices[i].q.x() - a.x(), dy = vertices[i].q.y() - a.y();
      const int64_t d2 = dx * dx + dy * dy;
      if (best < 0 || d2 < best) {
        best = d2;
        nearest = i;
      }
    }
    const PriorVertex& v = vertices[nearest];
    const double depth = PlaneDepth(K, v.n, v.offset, a.x() + 0.5, a.y() + 0.5);
    if (!(depth > 0) || !std::isfinite(depth)) continue;
    taken[{a.x(), a.y()}] = true;
    out.push_back({a, v.n, depth, v.offset, false});
  }
  return out;
}

// Delaunay-triangulates `vertices` (reliable ones and anchors), lifts every triangle that
// passes the tests to its 3-D plane and writes that plane into the pixels inside it that have
// no prior yet and where `accept`.
template <typename Accept>
void RasterizeTriangles(const std::vector<PriorVertex>& all, const Intr& K, const PlanarPriorOptions& o,
                        const Accept& accept, PlanarPrior* prior) {
  const int W = prior->map.width, H = prior->map.height;
  if (all.size() < 3) return;
  cv::Subdiv2D subdiv(cv::Rect(0, 0, W, H));
  std::map<std::pair<int, int>, int> index;  // pixel -> vertex
  for (size_t i = 0; i < all.size(); ++i) {
    const Eigen::Vector2i& p = all[i].q;
    subdiv.insert(cv::Point2f(static_cast<float>(p.x()) + 0.5f, static_cast<float>(p.y()) + 0.5f));
    index[{p.x(), p.y()}] = static_cast<int>(i);
  }
  std::vector<cv::Vec6f> triangles;
  subdiv.getTriangleList(triangles);

  for (const cv::Vec6f& t : triangles) {
    int ids[3];
    bool inside = true;
    for (int k = 0; k < 3 && inside; ++k) {
      const float u = t[2 * k], v = t[2 * k + 1];
      // Triangles touching Subdiv2D's virtual outer vertices lie partly outside the image.
      if (!(u >= 0 && v >= 0 && u < W && v < H)) {
        inside = false;
        break;
      }
      const auto it = index.find({static_cast<int>(std::lround(u - 0.5f)), static_cast<int>(std::lround(v - 0.5f))});
      if (it == index.end()) inside = false;
      else ids[k] = it->second;
    }
    if (!inside) continue;
    ++prior->triangles;

    Eigen::Vector2d uv[3];
    Eigen::Vector3d P[3];
    int real = 0;
    for (int k = 0; k < 3; ++k) {
      const PriorVertex& v = all[ids[k]];
      uv[k] = {v.q.x() + 0.5, v.q.y() + 0.5};
      P[k] = K.Ray(uv[k].x(), uv[k].y()) * v.depth;
      real += v.real ? 1 : 0;
    }
    if (real == 0) continue;  // only border anchors: no measurement behind it
    if (o.max_triangle_side > 0) {
      double side = 0;
      for (int k = 0; k < 3; ++k) side = std::max(side, (uv[k] - uv[(k + 1) % 3]).norm());
      if (side > o.max_triangle_side) continue;
    }
    // Image-space area: a sliver triangle has an ill-defined plane.
    const Eigen::Vector2d e1 = uv[1] - uv[0], e2 = uv[2] - uv[0];
    const double area2 = e1.x() * e2.y() - e1.y() * e2.x();
    if (std::abs(area2) < 1.0) continue;
    Eigen::Vector3d n = (P[1] - P[0]).cross(P[2] - P[0]);
    if (!(n.norm() > 0)) continue;
    n.normalize();
    if (n.dot(P[0]) > 0) n = -n;  // face the camera
    const Eigen::Vector3d centroid = (P[0] + P[1] + P[2]) / 3.0;
    if (std::abs(n.dot(centroid.normalized())) < o.min_view_cosine) continue;
    // Each vertex's own plane must predict the other two vertices' depths.
    bool consistent = true;
    for (int a = 0; a < 3 && consistent; ++a) {
      for (int b = 0; b < 3 && consistent; ++b) {
        if (a == b) continue;
        const PriorVertex& va = all[ids[a]];
        const double predicted = PlaneDepth(K, va.n, va.offset, uv[b].x(), uv[b].y());
        consistent = predicted > 0 && std::abs(predicted - P[b].z()) <= o.max_vertex_deviation * P[b].z();
      }
    }
    if (!consistent) continue;
    ++prior->triangles_used;

    const double offset = n.dot(P[0]);
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({uv[0].x(), uv[1].x(), uv[2].x()}) - 0.5)));
    const int x1 = std::min(W - 1, static_cast<int>(std::ceil(std::max({uv[0].x(), uv[1].x(), uv[2].x()}) - 0.5)));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({uv[0].y(), uv[1].y(), uv[2].y()}) - 0.5)));
    const int y1 = std::min(H - 1, static_cast<int>(std::ceil(std::max({uv[0].y(), uv[1].y(), uv[2].y()}) - 0.5)));
    const double sign = area2 > 0 ? 1.0 : -1.0;
    const double eps = 1e-9 * std::abs(area2);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if (prior->map.At(x, y, 0) > 0.0f || !accept(x, y)) continue;  // an earlier triangle covers it
        const Eigen::Vector2d p(x + 0.5, y + 0.5);
        bool in = true;
        for (int k = 0; k < 3 && in; ++k) {
          const Eigen::Vector2d a = uv[k], b = uv[(k + 1) % 3];
          const double edge = (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
          in = sign * edge >= -eps;
        }
        if (!in) continue;
        const double depth = PlaneDepth(K, n, offset, p.x(), p.y());
        if (!(depth > 0) || !std::isfinite(depth)) continue;
        prior->map.At(x, y, 0) = static_cast<float>(depth);
        for (int c = 0; c < 3; ++c) prior->map.At(x, y, 1 + c) = static_cast<float>(n[c]);
        ++prior->pixels;
      }
    }
  }
}

}  // namespace

PlanarPrior BuildPlanarPrior(const PatchMatchOutput& run, const Camera& camera,
                             const PlanarPriorOptions& o, const LabelMap* labels) {
  o.Check();
  const int W = camera.width, H = camera.height;
  Require(run.depth.width == W && run.depth.height == H && run.normal.width == W &&
              run.normal.height == H && run.normal.channels == 3 && run.cost.width == W &&
              run.cost.height == H,
          "planar prior: the first run's maps are not " + std::to_string(W) + "x" + std::to_string(H));
  Require(!labels || (labels->width == W && labels->height == H),
          "planar prior: the instance labels are not " + std::to_string(W) + "x" + std::to_string(H));
  const Intr K{camera.fx(), camera.fy(), camera.cx(), camera.cy()};
  PlanarPrior prior;
  prior.map = DenseMap(W, H, 4, 0.0f);

  // The cheapest reliable pixel of every cell (ties: the first in raster order).
  for (int cy = 0; cy < H; cy += o.cell_size) {
    for (int cx = 0; cx < W; cx += o.cell_size) {
      int best_x = -1, best_y = -1;
      float best = 0.0f;
      for (int y = cy; y < std::min(cy + o.cell_size, H); ++y) {
        for (int x = cx; x < std::min(cx + o.cell_size, W); ++x) {
          const float c = run.cost.At(x, y);
          if ((best_x < 0 || c < best) && Reliable(run, K, o, x, y)) {
            best = c;
            best_x = x;
            best_y = y;
          }
        }
      }
      if (best_x >= 0) prior.vertices.emplace_back(best_x, best_y);
    }
  }
  if (prior.vertices.size() < 3) return prior;

  std::vector<PriorVertex> vertices;
  for (const Eigen::Vector2i& q : prior.vertices) {
    PriorVertex v;
    v.q = q;
    v.n = Eigen::Vector3d(run.normal.At(q.x(), q.y(), 0), run.normal.At(q.x(), q.y(), 1),
                          run.normal.At(q.x(), q.y(), 2));
    v.depth = run.depth.At(q.x(), q.y());
    v.offset = v.n.dot(K.Ray(q.x() + 0.5, q.y() + 0.5) * v.depth);
    vertices.push_back(v);
  }
  const auto append = [](std::vector<PriorVertex> a, const std::vector<PriorVertex>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  if (labels) {
    // One triangulation per instance, from that instance's vertices, for that instance's
    // pixels: a triangle with vertices on two instances (the box's side and its top, a wall
    // and the object before it) spans a crease or a depth edge, not a plane. Label 0 is
    // "unlabelled", not an instance. Instances in increasing label order.
    std::map<uint16_t, std::vector<PriorVertex>> by_label;
    for (const PriorVertex& v : vertices) {
      const uint16_t l = labels->at(v.q.x(), v.q.y());
      if (l != 0) by_label[l].push_back(v);
    }
    for (const auto& [label, own] : by_label) {
      const auto in_instance = [&, label = label](int x, int y) { return labels->at(x, y) == label; };
      RasterizeTriangles(append(own, BorderAnchors(own, K, W, H, o.border_spacing, in_instance)), K, o,
                         in_instance, &prior);
    }
  }
  // Every pixel still without a prior (all of them without labels): ACMP's triangulation of
  // all vertices.
  const auto any = [](int, int) { return true; };
  RasterizeTriangles(append(vertices, BorderAnchors(vertices, K, W, H, o.border_spacing, any)), K, o, any,
                     &prior);
  return prior;
}

DenseMap PriorInitialisedMaps(const DenseMap& first_run, const PlanarPrior& prior, float min_cost) {
  Require(first_run.channels == 5 && first_run.width == prior.map.width &&
              first_run.height == prior.map.height,
          "planar prior: the first run's maps do not match the prior");
  DenseMap init = first_run;
  const size_t N = static_cast<size_t>(init.width) * init.height;
  for (size_t i = 0; i < N; ++i) {
    if (!(prior.map.Plane(0)[i] > 0.0f) || init.Plane(4)[i] < min_cost) continue;
    for (int c = 0; c < 4; ++c) init.Plane(c)[i] = prior.map.Plane(c)[i];
  }
  return init;
}

}  // namespace sdmvs
