#include "sdmvs/io/view_selection.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

void CheckOptions(const ViewSelectionOptions& o) {
  Require(o.max_src_images >= 1 && o.max_src_images <= 32,
          "--max_src_images must be in 1..32, got " + std::to_string(o.max_src_images));
  Require(std::isfinite(o.min_triangulation_angle) && o.min_triangulation_angle >= 0 &&
              o.min_triangulation_angle < 180,
          "--min_triangulation_angle must be in [0, 180) degrees, got " +
              std::to_string(o.min_triangulation_angle));
  Require(std::isfinite(o.theta0) && o.theta0 >= 0, "view selection theta0 must be >= 0 degrees");
  Require(std::isfinite(o.sigma1) && o.sigma1 > 0 && std::isfinite(o.sigma2) && o.sigma2 > 0,
          "view selection sigma1 and sigma2 must be > 0 degrees");
}

// MVSNet's score of one shared point seen from centres ca and cb; 0 below the minimum angle.
double PointScore(const Eigen::Vector3d& X, const Eigen::Vector3d& ca, const Eigen::Vector3d& cb,
                  const ViewSelectionOptions& o) {
  const Eigen::Vector3d ra = ca - X, rb = cb - X;
  const double na = ra.norm(), nb = rb.norm();
  if (na <= 0 || nb <= 0) return 0;
  const double cosine = std::clamp(ra.dot(rb) / (na * nb), -1.0, 1.0);
  const double theta = std::acos(cosine) * kRadToDeg;
  if (theta < o.min_triangulation_angle) return 0;
  const double sigma = theta <= o.theta0 ? o.sigma1 : o.sigma2;
  const double d = theta - o.theta0;
  return std::exp(-d * d / (2 * sigma * sigma));
}

bool Contains(const std::vector<int>& v, int x) { return std::find(v.begin(), v.end(), x) != v.end(); }

// Viewing direction (camera +z) in world coordinates.
Eigen::Vector3d ViewDirection(const Camera& c) { return c.R.row(2).transpose(); }

// Sources for a view without scored ones: the nearest centres among views that look within
// 90 degrees of its viewing direction.
std::vector<int> NearestSources(const Model& model, int ref, int count) {
  const Eigen::Vector3d c = model.views[ref].camera.Center();
  const Eigen::Vector3d d = ViewDirection(model.views[ref].camera);
  std::vector<std::pair<double, int>> candidates;
  for (int s = 0; s < static_cast<int>(model.views.size()); ++s) {
    if (s == ref) continue;
    if (ViewDirection(model.views[s].camera).dot(d) <= 0) continue;  // angle >= 90 degrees
    candidates.emplace_back((model.views[s].camera.Center() - c).norm(), s);
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<int> out;
  for (const auto& [distance, s] : candidates) {
    if (static_cast<int>(out.size()) >= count) break;
    out.push_back(s);
  }
  return out;
}

// Linear-interpolated percentile of sorted values, p in [0, 1].
double Percentile(const std::vector<double>& sorted, double p) {
  const double pos = p * (sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - lo) * (sorted[hi] - sorted[lo]);
}

// Depths (camera z > 0) of every sparse point that projects into view r's image, observed
// by it or not.
std::vector<double> DepthsInImage(const Model& model, int r) {
  const Camera& camera = model.views[r].camera;
  std::vector<double> depths;
  for (const SparsePoint& p : model.points) {
    double z = 0;
    const Eigen::Vector2d uv = camera.Project(p.xyz, &z);
    if (z > 0 && std::isfinite(z) && uv.x() >= 0 && uv.y() >= 0 && uv.x() < camera.width &&
        uv.y() < camera.height) {
      depths.push_back(z);
    }
  }
  return depths;
}

}  // namespace

double PairScore(const Model& model, int a, int b, const ViewSelectionOptions& options) {
  const int n = static_cast<int>(model.views.size());
  Require(a >= 0 && a < n && b >= 0 && b < n,
          "PairScore: view index out of range (" + std::to_string(a) + ", " + std::to_string(b) +
              " of " + std::to_string(n) + ")");
  if (a == b) return 0;
  const Eigen::Vector3d ca = model.views[a].camera.Center();
  const Eigen::Vector3d cb = model.views[b].camera.Center();
  double score = 0;
  for (const SparsePoint& p : model.points) {
    if (Contains(p.views, a) && Contains(p.views, b)) score += PointScore(p.xyz, ca, cb, options);
  }
  return score;
}

std::vector<Problem> SelectViews(const Model& model, const ViewSelectionOptions& options) {
  CheckOptions(options);
  const int n = static_cast<int>(model.views.size());
  std::vector<Eigen::Vector3d> centres(n);
  for (int i = 0; i < n; ++i) centres[i] = model.views[i].camera.Center();

  // All pair scores in one pass over the tracks (equal to PairScore for every pair).
  const bool use_pairs = !model.pairs.empty();
  std::vector<double> scores;
  if (!use_pairs) {
    scores.assign(static_cast<size_t>(n) * n, 0.0);
    for (const SparsePoint& p : model.points) {
      for (size_t i = 0; i < p.views.size(); ++i) {
        for (size_t j = i + 1; j < p.views.size(); ++j) {
          const int a = p.views[i], b = p.views[j];
          if (a == b || a < 0 || b < 0 || a >= n || b >= n) continue;
          const double s = PointScore(p.xyz, centres[a], centres[b], options);
          scores[static_cast<size_t>(a) * n + b] += s;
          scores[static_cast<size_t>(b) * n + a] += s;
        }
      }
    }
  }

  // Depths (camera z > 0) of the points each view observes.
  std::vector<std::vector<double>> depths(n);
  for (const SparsePoint& p : model.points) {
    for (int v : p.views) {
      if (v < 0 || v >= n) continue;
      const double z = model.views[v].camera.ToCamera(p.xyz).z();
      if (z > 0 && std::isfinite(z)) depths[v].push_back(z);
    }
  }

  std::vector<Problem> problems(n);
  for (int r = 0; r < n; ++r) {
    Problem& problem = problems[r];
    problem.ref = r;
    if (use_pairs) {
      if (static_cast<size_t>(r) < model.pairs.size()) {
        for (int s : model.pairs[r]) {
          if (s < 0 || s >= n || s == r || Contains(problem.srcs, s)) continue;
          if (static_cast<int>(problem.srcs.size()) >= options.max_src_images) break;
          problem.srcs.push_back(s);
        }
      }
    } else {
      std::vector<int> order;
      for (int s = 0; s < n; ++s) {
        if (s != r && scores[static_cast<size_t>(r) * n + s] > 0) order.push_back(s);
      }
      std::stable_sort(order.begin(), order.end(), [&](int x, int y) {
        return scores[static_cast<size_t>(r) * n + x] > scores[static_cast<size_t>(r) * n + y];
      });
      if (static_cast<int>(order.size()) > options.max_src_images) order.resize(options.max_src_images);
      problem.srcs = order;
    }
    if (problem.srcs.empty()) problem.srcs = NearestSources(model, r, options.max_src_images);

    const bool given = static_cast<size_t>(r) < model.depth_min.size() &&
                       static_cast<size_t>(r) < model.depth_max.size() &&
                       model.depth_min[r] > 0 && model.depth_max[r] > 0;
    if (given) {
      problem.depth_min = model.depth_min[r];
      problem.depth_max = model.depth_max[r];
    } else {
      // A view that observes no sparse point (its keypoints were dropped, or the model lists
      // none) still looks at the scene: the points that project into its image give its range.
      std::vector<double>& z = depths[r];
      if (z.empty()) z = DepthsInImage(model, r);
      if (z.empty()) {
        throw Error("view '" + model.views[r].name + "' (index " + std::to_string(r) +
                    ") has no sparse point in front of it and the input gives no depth range; "
                    "set --depth_min and --depth_max");
      }
      std::sort(z.begin(), z.end());
      problem.depth_min = 0.75 * Percentile(z, 0.01);
      problem.depth_max = 1.25 * Percentile(z, 0.99);
    }
    if (!(problem.depth_min > 0 && problem.depth_max > problem.depth_min &&
          std::isfinite(problem.depth_max))) {
      throw Error("view '" + model.views[r].name + "': invalid depth range [" +
                  std::to_string(problem.depth_min) + ", " + std::to_string(problem.depth_max) +
                  "]; set --depth_min and --depth_max");
    }
  }
  return problems;
}

}  // namespace sdmvs
