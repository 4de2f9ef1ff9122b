// The consistency rule of fusion (DESIGN §4), shared by the one-pass fusion (FuseDepthMaps)
// and the two-phase one that runs across ranks (fusion_candidates.cpp), so that both make the
// same floating-point operations in the same order and therefore the same bytes. The functions
// are out of line (fusion_rule.cpp) so that both callers run the very same machine code, even
// where a compiler could contract differently after inlining (e.g. into FMAs).
#pragma once
#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sdmvs/io/ply.h"
#include "sdmvs/mvs/fusion/fusion.h"

namespace sdmvs::fusion_rule {

constexpr double kPi = 3.14159265358979323846;

// Per-view constants of the projection, precomputed once so the inner loop is plain algebra.
struct ProjectionCache {
  Eigen::Matrix3d K;
  Eigen::Matrix3d K_inv;
  Eigen::Matrix3d R;
  Eigen::Matrix3d R_t;  // camera -> world rotation
  Eigen::Vector3d t;
  int width = 0;
  int height = 0;

  ProjectionCache(const Camera& camera, int map_width, int map_height)
      : K(camera.K),
        K_inv(camera.K.inverse()),
        R(camera.R),
        R_t(camera.R.transpose()),
        t(camera.t),
        width(map_width),
        height(map_height) {}

  // World point of pixel (x, y) (its centre) at camera-z depth.
  Eigen::Vector3d PixelToWorld(int x, int y, double depth) const {
    const Eigen::Vector3d ray = K_inv * Eigen::Vector3d(x + 0.5, y + 0.5, 1.0);
    return R_t * (ray * (depth / ray.z()) - t);
  }
};

struct Thresholds {
  double max_reproj_sq;
  double max_depth_diff;
  double cos_max_normal_error;
  explicit Thresholds(const FusionOptions& o)
      : max_reproj_sq(o.max_reproj_error * o.max_reproj_error),
        max_depth_diff(o.max_depth_diff),
        cos_max_normal_error(std::cos(o.max_normal_error * kPi / 180.0)) {}
};

// A reference pixel with a usable depth and normal.
struct RefPixel {
  double depth;
  Eigen::Vector3d X;       // world point
  Eigen::Vector3d n_w;     // unit world normal
  Eigen::Vector2d centre;  // pixel centre
};

// World point of map pixel `pixel` (y * width + x) at camera-z `depth`, and the unit world
// normal of a camera-frame normal (false when it is zero or not finite). Both fusion paths get
// their points and normals from these two, from the same float map values.
Eigen::Vector3d PixelPoint(const ProjectionCache& camera, size_t pixel, double depth);
bool PixelNormal(const ProjectionCache& camera, const float normal[3], Eigen::Vector3d* n_w);

// False when the depth or the normal of (x, y) is missing or not finite.
bool MakeRefPixel(const FusionView& rv, const ProjectionCache& rc, int x, int y, RefPixel* out);

// The pixel of source `sc` that world point X falls in; false when it is behind the camera or
// outside the map.
bool ProjectToSource(const ProjectionCache& sc, const Eigen::Vector3d& X, size_t* src_pixel);

// The first two tests of SourceAgrees: source pixel `src_pixel` with depth `src_depth`,
// back-projected and projected into the reference, lands within sqrt(max_reproj_sq) pixels of
// `ref_centre` at a camera depth within max_depth_diff (relative) of `ref_depth`; on success
// the source's world point. (Also the depth stage's source agreement, source_agreement.h.)
bool DepthAgrees(const Eigen::Vector2d& ref_centre, double ref_depth, const ProjectionCache& rc,
                 const ProjectionCache& sc, size_t src_pixel, double src_depth, double max_reproj_sq,
                 double max_depth_diff, Eigen::Vector3d* point);

// The three tests (reprojection error, relative depth difference, normal angle) of source
// pixel `src_pixel` against the reference pixel; on success, the source's world point and
// unit world normal.
bool SourceAgrees(const RefPixel& ref, const ProjectionCache& rc, const FusionView& sv,
                  const ProjectionCache& sc, size_t src_pixel, const Thresholds& limits,
                  Eigen::Vector3d* point, Eigen::Vector3d* normal);

// One agreeing source pixel as the accumulation needs it.
struct Agreement {
  uint32_t view;
  Eigen::Vector3d point;
  Eigen::Vector3d normal;
  const uint8_t* rgb;  // the source pixel's colour, nullptr when the view has none
};

// The fused point: the mean of the reference and agreeing points, normals and colours.
void AppendFusedPoint(const RefPixel& ref, uint32_t ref_view, const uint8_t* ref_rgb,
                      const std::vector<Agreement>& agreements, PointCloud* cloud);

}  // namespace sdmvs::fusion_rule
