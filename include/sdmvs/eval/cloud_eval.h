// Point-cloud evaluation with the ETH3D definitions: at tolerance tau, accuracy is the share
// of reconstruction points within tau of the ground truth, completeness the share of ground-
// truth points within tau of the reconstruction, F1 their harmonic mean. Nearest neighbours
// come from kd-trees (nanoflann). The GT may be a point cloud or a mesh, whose faces are then
// sampled uniformly into points.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace sdmvs {

struct CloudEvalOptions {
  std::vector<double> tolerances = {0.01, 0.02, 0.05};  // scene units, ascending not required
  double voxel_size = 0;            // scene units: both clouds reduced to one point (the mean)
                                    // per occupied voxel first; 0 = off
  double mesh_sample_spacing = 0;   // scene units between samples of a GT mesh; 0 = the
                                    // smallest tolerance / 4
  size_t max_mesh_samples = 20000000;  // cap: the spacing grows when the mesh would need more

  void Check() const;   // throws Error naming the option
  void Print() const;
};

struct ToleranceResult {
  double tolerance = 0;     // scene units
  double accuracy = 0;      // share of reconstruction points within tolerance of GT, 0..1
  double completeness = 0;  // share of GT points within tolerance of the reconstruction, 0..1
  double f1 = 0;            // harmonic mean, 0 when both are 0
};

struct CloudEvalResult {
  size_t reconstruction_points = 0;   // after voxel down-sampling
  size_t gt_points = 0;               // after sampling a mesh and voxel down-sampling
  double mean_accuracy_distance = 0;       // scene units, reconstruction -> GT
  double median_accuracy_distance = 0;
  double mean_completeness_distance = 0;   // scene units, GT -> reconstruction
  double median_completeness_distance = 0;
  std::vector<ToleranceResult> per_tolerance;  // in options.tolerances order

  void Print() const;                 // a table on stdout
  std::string ToJson() const;         // one JSON object, pretty-printed
};

// Points that sample the triangles uniformly by area, one per spacing^2 on average (each
// face gets floor(area / spacing^2) samples plus one more with the fractional remainder as
// probability). Deterministic for a given seed.
std::vector<Eigen::Vector3f> SampleTriangles(const std::vector<Eigen::Vector3f>& vertices,
                                             const std::vector<std::array<uint32_t, 3>>& faces,
                                             double spacing, uint64_t seed = 1);

// One point (the mean) per occupied voxel of edge voxel_size.
std::vector<Eigen::Vector3f> VoxelDownsample(const std::vector<Eigen::Vector3f>& points,
                                             double voxel_size);

CloudEvalResult EvaluateCloud(const std::vector<Eigen::Vector3f>& reconstruction,
                              const std::vector<Eigen::Vector3f>& gt,
                              const CloudEvalOptions& options);

// Reads both files (each a PLY point cloud, or a mesh as .ply with faces / .obj / .off, whose
// faces are then sampled at options.mesh_sample_spacing), evaluates, prints the table, writes
// json_path when not empty (atomic).
CloudEvalResult RunCloudEval(const std::string& reconstruction_path, const std::string& gt_path,
                             const CloudEvalOptions& options, const std::string& json_path);

}  // namespace sdmvs
