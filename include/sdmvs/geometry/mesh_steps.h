// The steps around surface reconstruction (RunMeshing, surface.h): what goes into a mesher
// (usable points, thinned to a budget) and what is done to its output (unused vertices, small
// pieces, per-vertex normals and colours, how much of the cloud the surface covers).
#pragma once
#include <cstddef>
#include <vector>

#include "sdmvs/geometry/mesh.h"
#include "sdmvs/io/ply.h"

namespace sdmvs {

// The points a mesher can use, with their attributes: a finite position and, when
// `need_normals`, a finite normal of length >= 0.5 (normalised; fused clouds mark "no
// normal" by 0). Points at the same position are merged into one (their mean normal and
// colour): the Delaunay-based meshers insert each position once, and a duplicate whose
// normal disagrees only makes the implicit function noisier.
// *unusable and *duplicates (when not null) count the points dropped and merged.
PointCloud UsablePoints(const PointCloud& cloud, bool need_normals, size_t* unusable = nullptr,
                        size_t* duplicates = nullptr);

// At most `max_points` points: the mean point (normal, colour; views dropped) of every occupied
// cube of a grid whose cell is the smallest of a geometric series that fits. *cell gets that
// cell, 0 when the cloud already fits (returned as it is) or max_points is 0. Deterministic: the
// output is ordered by cell.
PointCloud ThinToBudget(const PointCloud& cloud, size_t max_points, double* cell);

// Drops vertices no face uses (renumbering the faces, keeping per-vertex attributes).
void RemoveUnusedVertices(Mesh* mesh);

// Removes the connected pieces (faces sharing a vertex) that fewer than
// min_share * points.size() of `points` support, then unused vertices: a point supports the
// piece of its nearest vertex when that vertex is within `reach` (a point whose piece was trimmed
// away supports nothing rather than a piece far off). Returns how many pieces went; min_share 0
// keeps all.
size_t RemoveSmallComponents(Mesh* mesh, const std::vector<Eigen::Vector3f>& points,
                             double min_share, double reach);

// Per-vertex unit normals: the area-weighted mean of the incident faces' normals (front side =
// counter-clockwise), (0, 0, 1) for a vertex whose faces have no area.
void ComputeVertexNormals(Mesh* mesh);

// Per-vertex colours: the mean colour of the 4 nearest points of `cloud`; none when the cloud
// has no colours.
void TransferVertexColors(Mesh* mesh, const PointCloud& cloud);

// Share of `points` within max_distance of the mesh (distance to the triangles around the
// nearest vertex); 0 for an empty mesh.
double CoveredShare(const Mesh& mesh, const std::vector<Eigen::Vector3f>& points,
                    double max_distance);

}  // namespace sdmvs
