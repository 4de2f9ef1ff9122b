#include "sdmvs/geometry/point_cleanup.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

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

// The points (and their attributes) at `keep`, in that order.
PointCloud Subset(const PointCloud& cloud, const std::vector<size_t>& keep) {
  PointCloud out;
  out.points.reserve(keep.size());
  for (size_t i : keep) out.points.push_back(cloud.points[i]);
  if (!cloud.normals.empty()) {
    for (size_t i : keep) out.normals.push_back(cloud.normals[i]);
  }
  if (!cloud.colors.empty()) {
    for (size_t i : keep) out.colors.push_back(cloud.colors[i]);
  }
  if (!cloud.visibility.empty()) {
    for (size_t i : keep) out.visibility.push_back(cloud.visibility[i]);
  }
  return out;
}

bool IsUsableNormal(const Eigen::Vector3f& n) {
  return n.allFinite() && n.squaredNorm() > 0.25f;  // fused normals are unit; 0 marks "none"
}

// Orients estimated normals: where the cloud had a usable normal, the estimate is flipped to
// agree with it; elsewhere it follows the majority of its nearest neighbours that had one
// (searching up to `max_neighbors`). Returns the indices that found no such neighbour.
std::vector<size_t> OrientByExistingNormals(const std::vector<Eigen::Vector3f>& points,
                                            const std::vector<bool>& usable,
                                            const std::vector<Eigen::Vector3f>& existing,
                                            int k, std::vector<Eigen::Vector3f>* estimated) {
  std::vector<Eigen::Vector3f> anchor_points;
  std::vector<Eigen::Vector3f> anchor_normals;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!usable[i]) continue;
    if ((*estimated)[i].dot(existing[i]) < 0) (*estimated)[i] = -(*estimated)[i];
    anchor_points.push_back(points[i]);
    anchor_normals.push_back((*estimated)[i]);
  }
  std::vector<size_t> unresolved;
  if (anchor_points.empty()) {
    for (size_t i = 0; i < points.size(); ++i) unresolved.push_back(i);
    return unresolved;
  }
  gi::PointKdTree tree(anchor_points);
  std::vector<uint32_t> indices;
  std::vector<float> distances;
  for (size_t i = 0; i < points.size(); ++i) {
    if (usable[i]) continue;
    tree.Knn(points[i], static_cast<size_t>(k), &indices, &distances);
    double vote = 0;
    for (uint32_t j : indices) vote += (*estimated)[i].dot(anchor_normals[j]);
    if (vote == 0) {
      unresolved.push_back(i);
    } else if (vote < 0) {
      (*estimated)[i] = -(*estimated)[i];
    }
  }
  return unresolved;
}

void RunOutlierStep(const CleanupOptions& options, PointCloud* cloud, CleanupStep* step) {
  if (!options.remove_outliers) {
    step->note = "off";
    return;
  }
  if (cloud->points.size() <= static_cast<size_t>(options.outlier_neighbors)) {
    step->note = "skipped: no more points than outlier_neighbors";
    return;
  }
  step->ran = true;
  const std::vector<size_t> keep = gi::OutlierRemovalKeep(
      cloud->points, options.outlier_neighbors, options.outlier_percent, options.outlier_distance);
  std::ostringstream note;
  note << "removed " << cloud->points.size() - keep.size();
  if (options.outlier_distance > 0) {
    note << " with RMS neighbour distance > " << options.outlier_distance;
  } else {
    note << " (" << options.outlier_percent << " % worst)";
  }
  step->note = note.str();
  *cloud = Subset(*cloud, keep);
}

void RunGridStep(const CleanupOptions& options, PointCloud* cloud, CleanupStep* step) {
  if (options.grid_cell <= 0) {
    step->note = "off";
    return;
  }
  step->ran = true;
  *cloud = Subset(*cloud, gi::GridSimplifyKeep(cloud->points, options.grid_cell));
  std::ostringstream note;
  note << "cell " << options.grid_cell;
  step->note = note.str();
}

void RunNormalStep(const CleanupOptions& options, PointCloud* cloud, CleanupStep* step) {
  if (options.estimate_normals == "never") {
    step->note = "off";
    return;
  }
  const size_t n = cloud->points.size();
  std::vector<bool> usable(n, false);
  size_t num_usable = 0;
  if (cloud->normals.size() == n) {
    for (size_t i = 0; i < n; ++i) {
      usable[i] = IsUsableNormal(cloud->normals[i]);
      num_usable += usable[i] ? 1 : 0;
    }
  }
  if (options.estimate_normals == "missing" && num_usable == n) {
    step->note = "all " + std::to_string(n) + " points have normals";
    return;
  }
  if (n <= static_cast<size_t>(options.normal_neighbors)) {
    step->note = "skipped: no more points than normal_neighbors";
    return;
  }
  step->ran = true;
  std::vector<Eigen::Vector3f> estimated = gi::JetNormals(cloud->points, options.normal_neighbors);
  std::vector<bool> oriented(n, true);
  std::ostringstream note;
  if (num_usable == 0) {
    const size_t unreached =
        gi::MstOrientNormals(cloud->points, &estimated, options.normal_neighbors, &oriented);
    note << "estimated " << n << " normals, oriented by spanning tree";
    if (unreached > 0) note << ", " << unreached << " unreachable";
  } else {
    const std::vector<size_t> unresolved = OrientByExistingNormals(
        cloud->points, usable, cloud->normals, options.normal_neighbors, &estimated);
    for (size_t i : unresolved) oriented[i] = false;
    note << "estimated " << (options.estimate_normals == "always" ? n : n - num_usable)
         << " normals, oriented by the " << num_usable << " existing ones";
    if (!unresolved.empty()) note << ", " << unresolved.size() << " undecided";
  }
  if (options.estimate_normals == "missing" && num_usable > 0) {
    for (size_t i = 0; i < n; ++i) {
      if (usable[i]) estimated[i] = cloud->normals[i];
    }
  }
  cloud->normals = std::move(estimated);
  // A normal of unknown sign would put the surface inside out there: drop such points.
  if (!options.keep_unoriented) {
    std::vector<size_t> keep;
    keep.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      if (oriented[i]) keep.push_back(i);
    }
    if (keep.size() < n) {
      note << " (dropped)";
      *cloud = Subset(*cloud, keep);
    }
  }
  step->note = note.str();
}

void RunSmoothingStep(const CleanupOptions& options, PointCloud* cloud, CleanupStep* step) {
  if (options.smooth_iterations <= 0) {
    step->note = "off";
    return;
  }
  Require(cloud->normals.size() == cloud->points.size(),
          "--Cleanup.smooth_iterations needs normals, but the cloud has none and "
          "--Cleanup.estimate_normals is never");
  if (cloud->points.size() <= static_cast<size_t>(options.smooth_neighbors)) {
    step->note = "skipped: no more points than smooth_neighbors";
    return;
  }
  step->ran = true;
  double moved = 0;
  for (int i = 0; i < options.smooth_iterations; ++i) {
    moved = gi::BilateralSmooth(&cloud->points, &cloud->normals, options.smooth_neighbors,
                                options.smooth_sharpness);
  }
  std::ostringstream note;
  note << options.smooth_iterations << " passes, last moved " << moved;
  step->note = note.str();
}

}  // namespace

void CleanupOptions::Check() const {
  Require(outlier_neighbors >= 2 && outlier_neighbors <= 1000,
          "--Cleanup.outlier_neighbors must be in 2..1000, got " + std::to_string(outlier_neighbors));
  Require(std::isfinite(outlier_percent) && outlier_percent >= 0 && outlier_percent <= 100,
          "--Cleanup.outlier_percent must be in [0, 100], got " + std::to_string(outlier_percent));
  Require(std::isfinite(outlier_distance) && outlier_distance >= 0,
          "--Cleanup.outlier_distance must be >= 0 (0 = use outlier_percent), got " +
              std::to_string(outlier_distance));
  Require(std::isfinite(grid_cell) && grid_cell >= 0,
          "--Cleanup.grid_cell must be >= 0 (0 = off), got " + std::to_string(grid_cell));
  Require(estimate_normals == "missing" || estimate_normals == "always" || estimate_normals == "never",
          "--Cleanup.estimate_normals must be one of missing, always, never; got '" +
              estimate_normals + "'");
  Require(normal_neighbors >= 3 && normal_neighbors <= 1000,
          "--Cleanup.normal_neighbors must be in 3..1000, got " + std::to_string(normal_neighbors));
  Require(smooth_iterations >= 0 && smooth_iterations <= 100,
          "--Cleanup.smooth_iterations must be in 0..100, got " + std::to_string(smooth_iterations));
  Require(smooth_neighbors >= 3 && smooth_neighbors <= 1000,
          "--Cleanup.smooth_neighbors must be in 3..1000, got " + std::to_string(smooth_neighbors));
  Require(std::isfinite(smooth_sharpness) && smooth_sharpness > 0 && smooth_sharpness <= 90,
          "--Cleanup.smooth_sharpness must be in (0, 90] degrees, got " +
              std::to_string(smooth_sharpness));
}

void CleanupOptions::Print() const {
  std::cout << "CleanupOptions:\n"
            << "  remove_outliers = " << (remove_outliers ? "true" : "false") << "\n"
            << "  outlier_neighbors = " << outlier_neighbors << "\n"
            << "  outlier_percent = " << outlier_percent << "\n"
            << "  outlier_distance = " << outlier_distance << "\n"
            << "  grid_cell = " << grid_cell << "\n"
            << "  estimate_normals = " << estimate_normals << "\n"
            << "  normal_neighbors = " << normal_neighbors << "\n"
            << "  keep_unoriented = " << (keep_unoriented ? "true" : "false") << "\n"
            << "  smooth_iterations = " << smooth_iterations << "\n"
            << "  smooth_neighbors = " << smooth_neighbors << "\n"
            << "  smooth_sharpness = " << smooth_sharpness << "\n";
}

void CleanupReport::Print() const {
  std::cout << "Cleanup: " << points_in << " -> " << points_out << " points in " << std::fixed
            << std::setprecision(2) << seconds << " s\n";
  for (const CleanupStep& step : steps) {
    std::cout << "  " << std::left << std::setw(10) << step.name << std::right;
    if (step.ran) {
      std::cout << std::setw(10) << step.points_in << " -> " << std::setw(10) << step.points_out
                << "  " << std::setw(6) << step.seconds << " s  ";
    } else {
      std::cout << std::setw(10) << "-" << "    " << std::setw(10) << "-" << "  " << std::setw(6)
                << "-" << "    ";
    }
    std::cout << step.note << "\n";
  }
  std::cout.unsetf(std::ios::floatfield);
  std::cout << std::setprecision(6);
}

PointCloud CleanPointCloud(const PointCloud& cloud, const CleanupOptions& options,
                           CleanupReport* report) {
  options.Check();
  const size_t n = cloud.points.size();
  Require(cloud.normals.empty() || cloud.normals.size() == n,
          "cleanup: the cloud has " + std::to_string(cloud.normals.size()) + " normals for " +
              std::to_string(n) + " points");
  Require(cloud.colors.empty() || cloud.colors.size() == n,
          "cleanup: the cloud has " + std::to_string(cloud.colors.size()) + " colours for " +
              std::to_string(n) + " points");
  Require(cloud.visibility.empty() || cloud.visibility.size() == n,
          "cleanup: the cloud has " + std::to_string(cloud.visibility.size()) +
              " visibility lists for " + std::to_string(n) + " points");
  for (size_t i = 0; i < n; ++i) {
    Require(cloud.points[i].allFinite(),
            "cleanup: point " + std::to_string(i) + " has a non-finite coordinate");
  }

  const Clock::time_point start = Clock::now();
  CleanupReport local;
  local.points_in = n;
  PointCloud current = cloud;
  using StepFunction = void (*)(const CleanupOptions&, PointCloud*, CleanupStep*);
  const std::pair<const char*, StepFunction> steps[] = {{"outliers", RunOutlierStep},
                                                        {"grid", RunGridStep},
                                                        {"normals", RunNormalStep},
                                                        {"smoothing", RunSmoothingStep}};
  for (const auto& [name, function] : steps) {
    CleanupStep step;
    step.name = name;
    step.points_in = current.points.size();
    const Clock::time_point step_start = Clock::now();
    function(options, &current, &step);
    step.seconds = SecondsSince(step_start);
    step.points_out = current.points.size();
    local.steps.push_back(step);
  }
  local.points_out = current.points.size();
  local.seconds = SecondsSince(start);
  if (report != nullptr) *report = local;
  return current;
}

DigestRecord CleanupRecord(const std::string& input_ply, const CleanupOptions& options) {
  DigestRecord record = DigestRecord::ForOutput("cleaned cloud");
  record.Add("input", InputDigest(input_ply));
  record.AddOptions("Cleanup", options,
                    [](const auto& o, auto&& visit) { VisitCleanupOptions(o, visit); });
  return record;
}

CleanupReport RunCleanup(const std::string& input_ply, const std::string& output_ply,
                         const CleanupOptions& options) {
  options.Check();
  const Clock::time_point start = Clock::now();
  PointCloud cloud = ReadPly(input_ply);
  const DigestRecord record = CleanupRecord(input_ply, options);
  RemoveDigestRecord(output_ply);
  const std::string vis_path = input_ply + ".vis";
  if (std::filesystem::is_regular_file(vis_path)) {
    cloud.visibility = ReadPlyVisibility(vis_path);
    Require(cloud.visibility.size() == cloud.points.size(),
            "'" + vis_path + "' has " + std::to_string(cloud.visibility.size()) + " entries for " +
                std::to_string(cloud.points.size()) + " points in '" + input_ply + "'");
  }
  CleanupReport report;
  const PointCloud cleaned = CleanPointCloud(cloud, options, &report);
  if (cleaned.visibility.empty()) {
    WritePly(output_ply, cleaned);
  } else {
    WritePlyVisibility(output_ply, cleaned);
  }
  WriteDigestRecord(output_ply, record);
  report.digest = record.Digest();
  report.seconds = SecondsSince(start);
  report.Print();
  std::cout << "Wrote " << output_ply << "\n";
  return report;
}

}  // namespace sdmvs
