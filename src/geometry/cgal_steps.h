// Internal: the CGAL algorithms behind point_cleanup.cpp and surface.cpp, one per .cpp file
// (each CGAL unit costs up to a minute and 2.5 GB to compile, so a change rebuilds one).
// Everything crosses this boundary as plain Eigen vectors; each unit picks its own kernel.
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "sdmvs/geometry/mesh.h"

namespace sdmvs::geometry_internal {

// Indices (ascending) of the points CGAL::remove_outliers keeps. distance > 0: every point
// whose RMS distance to its k neighbours exceeds it goes; else the `percent` worst go.
std::vector<size_t> OutlierRemovalKeep(const std::vector<Eigen::Vector3f>& points, int k,
                                       double percent, double distance);

// Indices (ascending) of the points CGAL::grid_simplify_point_set keeps (one per cell).
std::vector<size_t> GridSimplifyKeep(const std::vector<Eigen::Vector3f>& points, double cell);

// Unoriented unit normals by CGAL::jet_estimate_normals.
std::vector<Eigen::Vector3f> JetNormals(const std::vector<Eigen::Vector3f>& points, int k);

// Orients `normals` in place by CGAL::mst_orient_normals (the top-most point's normal points
// up, which is outward for a closed object). oriented[i] is false for points the spanning
// tree did not reach. Returns how many were not reached.
size_t MstOrientNormals(const std::vector<Eigen::Vector3f>& points,
                        std::vector<Eigen::Vector3f>* normals, int k, std::vector<bool>* oriented);

// One pass of CGAL::bilateral_smooth_point_set; points and normals updated in place, order
// kept. Returns the mean point displacement (CGAL's return value).
double BilateralSmooth(std::vector<Eigen::Vector3f>* points, std::vector<Eigen::Vector3f>* normals,
                       int k, double sharpness_degrees);

// Surfaces, untrimmed; the parameters are MeshOptions' fields of the same names (passed one
// by one so that editing surface.h does not rebuild the CGAL units). radius and distance
// are in multiples of `spacing`; `growth` scales the size bounds away from the points
// (poisson_surface.cpp; 0 = uniform). CGAL's own failures come out as Error.
Mesh PoissonSurface(const std::vector<Eigen::Vector3f>& points,
                    const std::vector<Eigen::Vector3f>& normals, double spacing, double angle,
                    double radius, double distance, double growth);
Mesh ScaleSpaceSurface(const std::vector<Eigen::Vector3f>& points, int iterations, int neighbors,
                       int samples, bool separate_shells, bool force_manifold);
Mesh AdvancingFrontSurface(const std::vector<Eigen::Vector3f>& points, double radius_ratio_bound,
                           double beta);

// A polygon soup read by CGAL::IO::read_polygon_soup, fan-triangulated. Throws Error.
Mesh ReadPolygonSoup(const std::string& path);

}  // namespace sdmvs::geometry_internal
