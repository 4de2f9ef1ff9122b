// Point-cloud cleanup (DESIGN §4) with CGAL's point-set processing, in this order: outlier
// removal, optional grid simplification, normal estimation + orientation where normals are
// missing, optional bilateral smoothing. Each step is an option with a default; the report
// counts the points going into and coming out of every step.
#pragma once
#include <string>
#include <vector>

#include "sdmvs/io/ply.h"
#include "sdmvs/util/digest.h"

namespace sdmvs {

struct CleanupOptions {
  // --- outlier removal (CGAL::remove_outliers) ---
  bool remove_outliers = true;      // run the step at all
  int outlier_neighbors = 24;       // k nearest neighbours; a point's score is the root mean
                                    // square of its distances to them
  double outlier_percent = 2.0;     // percent of the points (highest score first) removed;
                                    // used when outlier_distance = 0
  double outlier_distance = 0;      // scene units: remove every point whose score exceeds it
                                    // (no percent cap); 0 = use outlier_percent
  // --- grid simplification (CGAL::grid_simplify_point_set) ---
  double grid_cell = 0;             // scene units, cell edge; 0 = off
  // --- normals (CGAL::jet_estimate_normals, CGAL::mst_orient_normals) ---
  std::string estimate_normals = "missing";  // missing | always | never. missing: estimate for
                                    // points whose normal is absent, zero or not finite
  int normal_neighbors = 18;        // k of the jet fit and of the orientation graph
  bool keep_unoriented = false;     // keep points whose estimated normal could not be oriented
                                    // (not reached by the spanning tree / no oriented
                                    // neighbour); by default they are removed
  // --- bilateral smoothing (CGAL::bilateral_smooth_point_set) ---
  int smooth_iterations = 0;        // passes; 0 = off
  int smooth_neighbors = 24;        // k of each pass
  double smooth_sharpness = 25;     // degrees: normals differing more are treated as an edge

  void Check() const;   // throws Error naming the option
  void Print() const;   // to stdout, one "  name = value" line per field
};

// Calls visit(name, field, help) for every field, in declaration order: the CLI's
// --Cleanup.<name> flags, the [Cleanup] section of --config and the run report come from it.
template <typename Options, typename Visitor>
void VisitCleanupOptions(Options& o, Visitor&& visit) {
  visit("remove_outliers", o.remove_outliers, "run outlier removal (true | false)");
  visit("outlier_neighbors", o.outlier_neighbors, "k nearest neighbours scoring a point (RMS distance)");
  visit("outlier_percent", o.outlier_percent, "percent of the points removed, worst first (outlier_distance = 0)");
  visit("outlier_distance", o.outlier_distance, "scene units: remove points scoring above it; 0 = use outlier_percent");
  visit("grid_cell", o.grid_cell, "scene units, grid simplification cell; 0 = off");
  visit("estimate_normals", o.estimate_normals, "missing | always | never");
  visit("normal_neighbors", o.normal_neighbors, "k of the jet fit and the orientation graph");
  visit("keep_unoriented", o.keep_unoriented, "keep points whose normal could not be oriented (true | false)");
  visit("smooth_iterations", o.smooth_iterations, "bilateral smoothing passes; 0 = off");
  visit("smooth_neighbors", o.smooth_neighbors, "k of each smoothing pass");
  visit("smooth_sharpness", o.smooth_sharpness, "degrees: normals differing more are an edge");
}

struct CleanupStep {
  std::string name;       // "outliers", "grid", "normals", "smoothing"
  bool ran = false;       // false when switched off or not needed
  size_t points_in = 0;
  size_t points_out = 0;
  double seconds = 0;
  std::string note;       // e.g. "estimated 1200 normals, 3 left unoriented"
};

struct CleanupReport {
  std::vector<CleanupStep> steps;
  size_t points_in = 0;
  size_t points_out = 0;
  double seconds = 0;
  std::string digest;     // of the output's digest record

  void Print() const;   // one line per step, to stdout
};

// Runs the enabled steps on a copy of `cloud`. Colours and visibility lists follow their
// points; normals are kept, estimated or updated as the options say. *report may be null.
PointCloud CleanPointCloud(const PointCloud& cloud, const CleanupOptions& options,
                           CleanupReport* report);

// The digest record of a cleaned cloud (sdmvs/util/digest.h): the cleanup options and the
// input's digest (its own record's, else its bytes').
DigestRecord CleanupRecord(const std::string& input_ply, const CleanupOptions& options);

// Reads input_ply, cleans it, writes output_ply (atomic, with .vis when the input had one) and
// then its digest record (CleanupRecord), prints the report and returns it.
CleanupReport RunCleanup(const std::string& input_ply, const std::string& output_ply,
                         const CleanupOptions& options);

}  // namespace sdmvs
