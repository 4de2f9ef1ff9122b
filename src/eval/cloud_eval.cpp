#include "sdmvs/eval/cloud_eval.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>

#include "geometry/point_kd_tree.h"
#include "sdmvs/core/error.h"
#include "sdmvs/geometry/surface.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/util/atomic_file.h"

namespace sdmvs {
namespace {

// Nearest-neighbour distance of every query point to `targets`.
std::vector<double> NearestDistances(const std::vector<Eigen::Vector3f>& queries,
                                     const std::vector<Eigen::Vector3f>& targets) {
  std::vector<double> distances(queries.size(), std::numeric_limits<double>::infinity());
  if (targets.empty()) return distances;
  geometry_internal::PointKdTree tree(targets);
  for (size_t i = 0; i < queries.size(); ++i) {
    double sq = 0;
    tree.Nearest(queries[i], &sq);
    distances[i] = std::sqrt(sq);
  }
  return distances;
}

double Share(const std::vector<double>& distances, double tolerance) {
  if (distances.empty()) return 0;
  const size_t within = static_cast<size_t>(
      std::count_if(distances.begin(), distances.end(), [&](double d) { return d <= tolerance; }));
  return static_cast<double>(within) / static_cast<double>(distances.size());
}

double Mean(const std::vector<double>& values) {
  if (values.empty()) return 0;
  double sum = 0;
  for (double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  return values[mid];
}

double TriangleArea(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
  return 0.5 * (b - a).cast<double>().cross((c - a).cast<double>()).norm();
}

// Points of a cloud file, or samples of a mesh file's faces.
std::vector<Eigen::Vector3f> LoadPoints(const std::string& path, const CloudEvalOptions& options,
                                        const char* role) {
  if (!FileHasFaces(path)) {
    std::vector<Eigen::Vector3f> points = ReadPly(path).points;
    std::cout << role << ": " << path << ", " << points.size() << " points\n";
    return points;
  }
  const Mesh mesh = ReadMesh(path);
  double area = 0;
  for (const auto& f : mesh.faces) {
    area += TriangleArea(mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]);
  }
  double spacing = options.mesh_sample_spacing > 0
                       ? options.mesh_sample_spacing
                       : *std::min_element(options.tolerances.begin(), options.tolerances.end()) / 4;
  const double wanted = area / (spacing * spacing);
  if (wanted > static_cast<double>(options.max_mesh_samples)) {
    spacing = std::sqrt(area / static_cast<double>(options.max_mesh_samples));
    std::cout << "note: sampling spacing raised to " << spacing << " to stay within "
              << options.max_mesh_samples << " samples\n";
  }
  std::vector<Eigen::Vector3f> points = SampleTriangles(mesh.vertices, mesh.faces, spacing);
  std::cout << role << ": " << path << ", mesh of " << mesh.faces.size() << " faces (area " << area
            << ") sampled at spacing " << spacing << " into " << points.size() << " points\n";
  return points;
}

}  // namespace

void CloudEvalOptions::Check() const {
  Require(!tolerances.empty(), "--tolerances must name at least one tolerance");
  for (double t : tolerances) {
    Require(std::isfinite(t) && t > 0, "--tolerances must be positive, got " + std::to_string(t));
  }
  Require(std::isfinite(voxel_size) && voxel_size >= 0,
          "--voxel_size must be >= 0 (0 = off), got " + std::to_string(voxel_size));
  Require(std::isfinite(mesh_sample_spacing) && mesh_sample_spacing >= 0,
          "--mesh_sample_spacing must be >= 0 (0 = smallest tolerance / 4), got " +
              std::to_string(mesh_sample_spacing));
  Require(max_mesh_samples >= 1000,
          "--max_mesh_samples must be >= 1000, got " + std::to_string(max_mesh_samples));
}

void CloudEvalOptions::Print() const {
  std::cout << "CloudEvalOptions:\n  tolerances =";
  for (size_t i = 0; i < tolerances.size(); ++i) std::cout << (i ? "," : " ") << tolerances[i];
  std::cout << "\n  voxel_size = " << voxel_size << "\n"
            << "  mesh_sample_spacing = " << mesh_sample_spacing << "\n"
            << "  max_mesh_samples = " << max_mesh_samples << "\n";
}

void CloudEvalResult::Print() const {
  std::cout << "reconstruction points " << reconstruction_points << ", GT points " << gt_points
            << "\n"
            << "distance reconstruction -> GT: mean " << mean_accuracy_distance << ", median "
            << median_accuracy_distance << "\n"
            << "distance GT -> reconstruction: mean " << mean_completeness_distance << ", median "
            << median_completeness_distance << "\n";
  std::cout << std::setw(12) << "tolerance" << std::setw(10) << "accuracy" << std::setw(14)
            << "completeness" << std::setw(8) << "F1" << "\n";
  for (const ToleranceResult& r : per_tolerance) {
    std::cout << std::setw(12) << r.tolerance << std::fixed << std::setprecision(4) << std::setw(10)
              << r.accuracy << std::setw(14) << r.completeness << std::setw(8) << r.f1 << "\n";
    std::cout.unsetf(std::ios::floatfield);
    std::cout << std::setprecision(6);
  }
}

std::string CloudEvalResult::ToJson() const {
  nlohmann::json j;
  j["reconstruction_points"] = reconstruction_points;
  j["gt_points"] = gt_points;
  j["mean_accuracy_distance"] = mean_accuracy_distance;
  j["median_accuracy_distance"] = median_accuracy_distance;
  j["mean_completeness_distance"] = mean_completeness_distance;
  j["median_completeness_distance"] = median_completeness_distance;
  j["per_tolerance"] = nlohmann::json::array();
  for (const ToleranceResult& r : per_tolerance) {
    j["per_tolerance"].push_back({{"tolerance", r.tolerance},
                                  {"accuracy", r.accuracy},
                                  {"completeness", r.completeness},
                                  {"f1", r.f1}});
  }
  return j.dump(2);
}

std::vector<Eigen::Vector3f> SampleTriangles(const std::vector<Eigen::Vector3f>& vertices,
                                             const std::vector<std::array<uint32_t, 3>>& faces,
                                             double spacing, uint64_t seed) {
  Require(std::isfinite(spacing) && spacing > 0,
          "mesh sampling needs a positive spacing, got " + std::to_string(spacing));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<Eigen::Vector3f> samples;
  const double per_area = 1.0 / (spacing * spacing);
  for (size_t f = 0; f < faces.size(); ++f) {
    for (uint32_t v : faces[f]) {
      Require(v < vertices.size(), "mesh face " + std::to_string(f) + " uses vertex " +
                                       std::to_string(v) + " of " + std::to_string(vertices.size()));
    }
    const Eigen::Vector3d a = vertices[faces[f][0]].cast<double>();
    const Eigen::Vector3d b = vertices[faces[f][1]].cast<double>();
    const Eigen::Vector3d c = vertices[faces[f][2]].cast<double>();
    const double expected = 0.5 * (b - a).cross(c - a).norm() * per_area;
    size_t count = static_cast<size_t>(expected);
    if (uniform(rng) < expected - static_cast<double>(count)) ++count;
    for (size_t s = 0; s < count; ++s) {
      // Uniform on the triangle: fold the unit square's upper half back onto the lower one.
      double u = uniform(rng);
      double v = uniform(rng);
      if (u + v > 1) {
        u = 1 - u;
        v = 1 - v;
      }
      samples.push_back((a + u * (b - a) + v * (c - a)).cast<float>());
    }
  }
  return samples;
}

std::vector<Eigen::Vector3f> VoxelDownsample(const std::vector<Eigen::Vector3f>& points,
                                             double voxel_size) {
  if (voxel_size <= 0 || points.empty()) return points;
  using Key = std::array<int64_t, 3>;
  std::vector<std::pair<Key, uint32_t>> keyed;
  keyed.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    Key key;
    for (int k = 0; k < 3; ++k) {
      key[static_cast<size_t>(k)] = static_cast<int64_t>(std::floor(points[i][k] / voxel_size));
    }
    keyed.emplace_back(key, static_cast<uint32_t>(i));
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<Eigen::Vector3f> out;
  for (size_t begin = 0; begin < keyed.size();) {
    size_t end = begin;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (end < keyed.size() && keyed[end].first == keyed[begin].first) {
      sum += points[keyed[end].second].cast<double>();
      ++end;
    }
    out.push_back((sum / static_cast<double>(end - begin)).cast<float>());
    begin = end;
  }
  return out;
}

CloudEvalResult EvaluateCloud(const std::vector<Eigen::Vector3f>& reconstruction,
                              const std::vector<Eigen::Vector3f>& gt,
                              const CloudEvalOptions& options) {
  options.Check();
  const std::vector<Eigen::Vector3f> rec = VoxelDownsample(reconstruction, options.voxel_size);
  const std::vector<Eigen::Vector3f> ref = VoxelDownsample(gt, options.voxel_size);
  Require(!ref.empty(), "evaluation: the ground truth has no points");
  const std::vector<double> to_gt = NearestDistances(rec, ref);
  const std::vector<double> to_rec = NearestDistances(ref, rec);

  CloudEvalResult result;
  result.reconstruction_points = rec.size();
  result.gt_points = ref.size();
  if (!rec.empty()) {
    result.mean_accuracy_distance = Mean(to_gt);
    result.median_accuracy_distance = Median(to_gt);
    result.mean_completeness_distance = Mean(to_rec);
    result.median_completeness_distance = Median(to_rec);
  } else {
    result.mean_completeness_distance = result.median_completeness_distance =
        std::numeric_limits<double>::infinity();
  }
  for (double tolerance : options.tolerances) {
    ToleranceResult r;
    r.tolerance = tolerance;
    r.accuracy = Share(to_gt, tolerance);
    r.completeness = Share(to_rec, tolerance);
    r.f1 = r.accuracy + r.completeness > 0
               ? 2 * r.accuracy * r.completeness / (r.accuracy + r.completeness)
               : 0;
    result.per_tolerance.push_back(r);
  }
  return result;
}

CloudEvalResult RunCloudEval(const std::string& reconstruction_path, const std::string& gt_path,
                             const CloudEvalOptions& options, const std::string& json_path) {
  options.Check();
  const std::vector<Eigen::Vector3f> rec = LoadPoints(reconstruction_path, options, "reconstruction");
  const std::vector<Eigen::Vector3f> gt = LoadPoints(gt_path, options, "ground truth");
  const CloudEvalResult result = EvaluateCloud(rec, gt, options);
  result.Print();
  if (!json_path.empty()) {
    nlohmann::json j = nlohmann::json::parse(result.ToJson());
    j["reconstruction"] = reconstruction_path;
    j["ground_truth"] = gt_path;
    j["voxel_size"] = options.voxel_size;
    const std::string text = j.dump(2) + "\n";
    WriteFileAtomically(json_path, [&](std::ostream& out) { out << text; });
    std::cout << "Wrote " << json_path << "\n";
  }
  return result;
}

}  // namespace sdmvs
