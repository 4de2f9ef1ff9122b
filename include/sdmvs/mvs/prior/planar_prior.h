// Planar prior of ACMP (Xu & Tao, "Planar Prior Assisted PatchMatch MVS", AAAI 2020), the
// backbone SD-MVS builds on: after a first photometric PatchMatch run, reliable pixels on a
// sparse grid are Delaunay-triangulated in the image, every triangle is lifted to the 3-D
// plane through its vertices, and each pixel inside a triangle gets that plane as its prior.
// The second photometric run and the geometric passes score hypotheses against it
// (kernels/problem.cl PlanarPriorCost), so planes propagate into textureless areas where the
// NCC cost carries no information. Host side, CPU, deterministic.
#pragma once
#include <vector>

#include <Eigen/Core>

#include "sdmvs/core/camera.h"
#include "sdmvs/core/dense_map.h"
#include "sdmvs/mvs/depth/patch_match.h"
#include "sdmvs/seg/instance_masks.h"

namespace sdmvs {

struct PlanarPriorOptions {
  int cell_size = 5;              // pixels: at most one vertex per cell_size^2 cell (the cheapest)
  float max_vertex_cost = 0.1f;   // aggregated cost (1 - NCC scale) below which a pixel is reliable
  // A reliable pixel's plane must predict the depth of at least `min_consistent_neighbours`
  // of its 4 neighbours at `consistency_step` pixels within `max_neighbour_deviation`
  // (relative): a locally planar, consistent estimate rather than an isolated lucky match.
  // 2, not 3: a pixel on the rim of a textureless area has one garbage neighbour inside it
  // and often one on another surface, and exactly those rim pixels must anchor the
  // triangles that cover the area (synthetic textured scene, measured: with 3 neighbours and
  // max_vertex_deviation 2 %, 11.6 % of its untextured pixels got a prior; with 2 and 5 %,
  // 24.5 %; the border anchors then raised it to 39 %).
  int consistency_step = 2;               // pixels
  int min_consistent_neighbours = 2;      // of 4
  float max_neighbour_deviation = 0.01f;  // relative depth
  // A triangle is skipped when a vertex's own plane predicts another vertex's depth worse
  // than this (relative): it spans a depth edge or a strongly curved surface. Vertex normals
  // are noisy (a 10 deg error over a 20 px side at 80 px/unit focal scale moves the
  // prediction by several %), so 5 % rather than the 1 % the depths are judged by.
  float max_vertex_deviation = 0.05f;     // relative depth
  float min_view_cosine = 0.17f;   // |cos| of the angle between normal and viewing ray (< 80 deg)
  float max_triangle_side = 0.0f;  // pixels, longest side of a used triangle; 0 = no limit
  // Pixels between anchors on the image border that take the plane of their nearest
  // reliable vertex (0 = none, ACMP's plain convex hull).
  int border_spacing = 20;

  void Check() const;  // throws Error naming the field
  void Print() const;  // "  name = value" per field
};

struct PlanarPrior {
  DenseMap map;  // 4 channels: depth, nx, ny, nz (camera frame); depth 0 = no prior
  std::vector<Eigen::Vector2i> vertices;  // the reliable grid pixels (border anchors not included)
  int triangles = 0;       // Delaunay triangles inside the image
  int triangles_used = 0;  // after the degenerate / oblique / inconsistent tests
  size_t pixels = 0;       // pixels with a prior
};

// The prior of one view from its first photometric run (depth, normal and cost maps at the
// camera's resolution). With instance `labels` (same size), a labelled pixel takes its prior
// from its own instance's vertices first, and only where those leave it uncovered from all
// vertices. Throws Error when the maps or labels do not match the camera.
PlanarPrior BuildPlanarPrior(const PatchMatchOutput& run, const Camera& camera,
                             const PlanarPriorOptions& options = PlanarPriorOptions(),
                             const LabelMap* labels = nullptr);

// The initial hypotheses of the run with the prior: the first run's maps (5 channels depth,
// nx, ny, nz, cost) where its cost is below `min_cost`, the prior plane where the cost is
// poorer and a prior exists.
DenseMap PriorInitialisedMaps(const DenseMap& first_run, const PlanarPrior& prior, float min_cost);

}  // namespace sdmvs
