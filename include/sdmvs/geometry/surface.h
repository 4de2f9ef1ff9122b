// Surface reconstruction (DESIGN §4): CGAL Poisson (default), scale-space or advancing-front
// meshing of a point cloud, trimming of faces far from the cloud, and mesh files in PLY
// (binary little-endian, faces as `list uchar int vertex_indices`), OBJ or OFF.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sdmvs/geometry/mesh.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/util/digest.h"

namespace sdmvs {

struct MeshOptions {
  std::string method = "poisson";   // poisson | scale_space | advancing_front
  double trim_distance = 2.0;       // multiples of the local spacing: a face goes when a vertex
                                    // or its centroid lies farther from its nearest input point
                                    // than trim_distance times that point's mean distance to
                                    // its spacing_neighbors neighbours (so sparse regions of a
                                    // fused cloud keep their faces); 0 = keep all faces
  int spacing_neighbors = 6;        // k of the average-spacing estimate
  int max_points = 60000;           // the cloud is thinned to about this many points (the mean
                                    // of each occupied voxel of a grid sized to fit) before
                                    // meshing, which bounds the time and memory of every
                                    // method (Middlebury Art, alone: 23.6 s and 245 MiB at
                                    // 60,000, 45.2 s and 350 MiB at 100,000, the same 99.4 % of
                                    // the points within 2 spacings); 0 = mesh every point
  double min_component = 0.002;     // share of the meshed points: a connected piece of the
                                    // trimmed mesh nearest to fewer of them goes (a blob
                                    // supported by a few stray points); 0 = keep every piece
  // --- poisson (CGAL::poisson_surface_reconstruction_delaunay); needs oriented normals ---
  double poisson_angle = 20;        // degrees, minimum triangle angle of the surface mesher
  double poisson_radius = 3;        // multiples of the average spacing, maximum triangle size
                                    // (CGAL's example uses 30: far coarser than the cloud)
  double poisson_distance = 0.375;  // multiples of the average spacing, surface approximation
  double poisson_growth = 1.0;      // away from the cloud, triangles may grow to this times
                                    // their distance from the nearest point (the implicit
                                    // surface closes far from the points, and trimming removes
                                    // that part: meshing it coarsely bounds time and memory);
                                    // 0 = the same size bounds everywhere
  // --- scale_space (CGAL::Scale_space_surface_reconstruction_3, alpha-shape mesher) ---
  int scale_iterations = 4;         // smoothing passes (scale increases)
  int scale_neighbors = 12;         // mean neighbours of the weighted-PCA smoother
  int scale_samples = 300;          // samples of the smoother's radius estimate
  bool scale_separate_shells = false;  // alpha-shape mesher: one shell per component
  bool scale_force_manifold = true;    // alpha-shape mesher: drop non-manifold faces (without
                                       // it a thin shell comes out partly double-layered)
  // --- advancing_front (CGAL::advancing_front_surface_reconstruction) ---
  double front_radius_ratio_bound = 5;  // candidate triangles with a larger radius ratio wait
  double front_beta = 0.52;         // radians, maximum dihedral angle change at a border

  void Check() const;   // throws Error naming the option
  void Print() const;   // to stdout
};

// Calls visit(name, field, help) for every field, in declaration order (CLI --Mesh.<name>,
// the [Mesh] section of --config, the run report).
template <typename Options, typename Visitor>
void VisitMeshOptions(Options& o, Visitor&& visit) {
  visit("method", o.method, "poisson | scale_space | advancing_front");
  visit("trim_distance", o.trim_distance, "multiples of the average spacing: faces farther from the cloud go; 0 = keep all");
  visit("spacing_neighbors", o.spacing_neighbors, "k of the average-spacing estimate");
  visit("max_points", o.max_points, "the cloud is thinned to about this many points (voxel means) before meshing; 0 = all");
  visit("min_component", o.min_component, "share of the meshed points: mesh pieces nearest to fewer go; 0 = keep all");
  visit("poisson_angle", o.poisson_angle, "degrees, minimum triangle angle (<= 30)");
  visit("poisson_radius", o.poisson_radius, "multiples of the average spacing, maximum triangle size");
  visit("poisson_distance", o.poisson_distance, "multiples of the average spacing, surface approximation error");
  visit("poisson_growth", o.poisson_growth, "away from the cloud triangles may grow to this times their distance from it (0..2); 0 = uniform");
  visit("scale_iterations", o.scale_iterations, "scale-space smoothing passes");
  visit("scale_neighbors", o.scale_neighbors, "scale-space smoother: mean neighbours");
  visit("scale_samples", o.scale_samples, "scale-space smoother: samples of the radius estimate");
  visit("scale_separate_shells", o.scale_separate_shells, "alpha-shape mesher: one shell per component (true | false)");
  visit("scale_force_manifold", o.scale_force_manifold, "alpha-shape mesher: drop non-manifold faces (true | false)");
  visit("front_radius_ratio_bound", o.front_radius_ratio_bound, "advancing front: radius-ratio bound of candidates");
  visit("front_beta", o.front_beta, "advancing front: radians, maximum dihedral change at a border");
}

struct MeshReport {
  std::string method;
  size_t input_points = 0;
  size_t unusable_points = 0;       // dropped: a non-finite coordinate, or (poisson) no normal
  size_t duplicate_points = 0;      // merged into another point at the same position
  size_t isolated_points = 0;       // left out: no neighbour within 10 spacings
  size_t meshed_points = 0;         // after thinning to max_points and leaving those out
  double voxel = 0;                 // scene units, the thinning grid's cell (0 = not thinned)
  double spacing = 0;               // scene units: over the meshed points, the median of each
                                    // one's mean distance to its spacing_neighbors nearest (a
                                    // mean would let a few stray points coarsen the mesh)
  size_t faces_before_trim = 0;
  size_t trimmed_faces = 0;         // far from the points
  size_t removed_components = 0;    // pieces below min_component
  size_t removed_component_faces = 0;
  size_t vertices = 0;              // after trimming
  size_t faces = 0;                 // after trimming
  double covered_share = 0;         // share of the meshed points within trim reach of a vertex
  double reconstruct_seconds = 0;
  double trim_seconds = 0;
  double seconds = 0;               // total including reading and writing
  std::string path;
  std::string digest;               // of the output's digest record (MeshRecord)

  void Print() const;
};

// Mean distance of each point to its k nearest neighbours (itself excluded), averaged.
// Throws Error when the cloud has fewer than k + 1 points.
double AverageSpacing(const std::vector<Eigen::Vector3f>& points, int k);

// Reconstructs a surface of `cloud` with options.method (no trimming). Poisson throws Error
// when the cloud has no normals.
Mesh ReconstructSurface(const PointCloud& cloud, const MeshOptions& options,
                        double average_spacing);

// Mean distance of every point to its k nearest neighbours (itself excluded).
std::vector<float> LocalSpacing(const std::vector<Eigen::Vector3f>& points, int k);

// The median over the points of LocalSpacing: robust to a few stray points far from the rest.
double MedianSpacing(const std::vector<Eigen::Vector3f>& points, int k);

// Removes faces with a vertex or the centroid farther than max_distance (scene units) from
// every point of `points`, then the vertices no face uses. Returns the faces removed.
size_t TrimMesh(Mesh* mesh, const std::vector<Eigen::Vector3f>& points, double max_distance);
// The same with a threshold per input point: a query q is near when |q - p| <= factor *
// local_spacing[p] for its nearest point p (local_spacing as from LocalSpacing).
size_t TrimMeshLocal(Mesh* mesh, const std::vector<Eigen::Vector3f>& points,
                     const std::vector<float>& local_spacing, double factor);

// Writes by extension: .ply (binary LE), .obj, .off. Atomic. Throws Error naming the path
// for another extension.
void WriteMesh(const std::string& path, const Mesh& mesh);
// Reads a triangle or polygon mesh (.ply, .obj, .off; polygons are fan-triangulated) with
// CGAL's readers. Throws Error naming the path.
Mesh ReadMesh(const std::string& path);
// True when `path` is an .obj/.off file or a PLY whose header declares faces (> 0).
bool FileHasFaces(const std::string& path);

// `sdmvs run` meshes a cloud of at least this many points and skips meshing (with a line
// saying so) below: fewer make no surface worth the name, and a run whose fusion found almost
// nothing should end with its cloud, not with a mesher's error.
inline constexpr size_t kMinMeshPoints = 100;

// The digest record of a mesh (sdmvs/util/digest.h): the mesh options and the input's digest
// (its own record's, else its bytes').
DigestRecord MeshRecord(const std::string& input_ply, const MeshOptions& options);

// Reads input_ply, reconstructs, trims, writes output_path (format by extension) and then its
// digest record (MeshRecord), prints and returns the report.
MeshReport RunMeshing(const std::string& input_ply, const std::string& output_path,
                      const MeshOptions& options);

}  // namespace sdmvs
