// The fusion consistency rule, out of line on purpose (see fusion_rule.h).
#include "mvs/fusion/fusion_rule.h"

#include <algorithm>

namespace sdmvs::fusion_rule {

Eigen::Vector3d PixelPoint(const ProjectionCache& camera, size_t pixel, double depth) {
  const int x = static_cast<int>(pixel % static_cast<size_t>(camera.width));
  const int y = static_cast<int>(pixel / static_cast<size_t>(camera.width));
  return camera.PixelToWorld(x, y, depth);
}

bool PixelNormal(const ProjectionCache& camera, const float normal[3], Eigen::Vector3d* n_w) {
  const Eigen::Vector3d n_c(normal[0], normal[1], normal[2]);
  const double n_norm = n_c.norm();
  if (!(n_norm > 0) || !std::isfinite(n_norm)) return false;
  *n_w = camera.R_t * (n_c / n_norm);
  return true;
}

bool MakeRefPixel(const FusionView& rv, const ProjectionCache& rc, int x, int y, RefPixel* out) {
  const size_t pixel = static_cast<size_t>(y) * rv.depth.width + x;
  const double depth = rv.depth.Plane(0)[pixel];
  if (!(depth > 0) || !std::isfinite(depth)) return false;
  const float normal[3] = {rv.normal.At(x, y, 0), rv.normal.At(x, y, 1), rv.normal.At(x, y, 2)};
  if (!PixelNormal(rc, normal, &out->n_w)) return false;
  out->depth = depth;
  out->X = PixelPoint(rc, pixel, depth);
  out->centre = Eigen::Vector2d(x + 0.5, y + 0.5);
  return true;
}

bool ProjectToSource(const ProjectionCache& sc, const Eigen::Vector3d& X, size_t* src_pixel) {
  const Eigen::Vector3d xs_cam = sc.R * X + sc.t;
  if (!(xs_cam.z() > 0)) return false;
  const Eigen::Vector3d xs_img = sc.K * xs_cam;
  const double u = xs_img.x() / xs_img.z();
  const double v = xs_img.y() / xs_img.z();
  if (!(u >= 0 && v >= 0 && u < sc.width && v < sc.height)) return false;
  const int sx = static_cast<int>(std::floor(u));
  const int sy = static_cast<int>(std::floor(v));
  *src_pixel = static_cast<size_t>(sy) * sc.width + sx;
  return true;
}

bool DepthAgrees(const Eigen::Vector2d& ref_centre, double ref_depth, const ProjectionCache& rc,
                 const ProjectionCache& sc, size_t src_pixel, double src_depth, double max_reproj_sq,
                 double max_depth_diff, Eigen::Vector3d* point) {
  if (!(src_depth > 0) || !std::isfinite(src_depth)) return false;
  // Back to the reference: where the source thinks the surface is.
  const Eigen::Vector3d Xs = PixelPoint(sc, src_pixel, src_depth);
  const Eigen::Vector3d xr_cam = rc.R * Xs + rc.t;
  if (!(xr_cam.z() > 0)) return false;
  const Eigen::Vector3d xr_img = rc.K * xr_cam;
  const Eigen::Vector2d xr(xr_img.x() / xr_img.z(), xr_img.y() / xr_img.z());
  if (!((xr - ref_centre).squaredNorm() < max_reproj_sq)) return false;
  if (!(std::abs(xr_cam.z() - ref_depth) / ref_depth < max_depth_diff)) return false;
  *point = Xs;
  return true;
}

bool SourceAgrees(const RefPixel& ref, const ProjectionCache& rc, const FusionView& sv,
                  const ProjectionCache& sc, size_t src_pixel, const Thresholds& limits,
                  Eigen::Vector3d* point, Eigen::Vector3d* normal) {
  Eigen::Vector3d Xs;
  if (!DepthAgrees(ref.centre, ref.depth, rc, sc, src_pixel, sv.depth.Plane(0)[src_pixel],
                   limits.max_reproj_sq, limits.max_depth_diff, &Xs)) {
    return false;
  }

  const size_t plane = static_cast<size_t>(sc.width) * sc.height;
  const float ns_c[3] = {sv.normal.data[src_pixel], sv.normal.data[plane + src_pixel],
                         sv.normal.data[2 * plane + src_pixel]};
  Eigen::Vector3d ns_w;
  if (!PixelNormal(sc, ns_c, &ns_w)) return false;
  if (!(ref.n_w.dot(ns_w) > limits.cos_max_normal_error)) return false;
  *point = Xs;
  *normal = ns_w;
  return true;
}

void AppendFusedPoint(const RefPixel& ref, uint32_t ref_view, const uint8_t* ref_rgb,
                      const std::vector<Agreement>& agreements, PointCloud* cloud) {
  Eigen::Vector3d point_sum = ref.X;
  Eigen::Vector3d normal_sum = ref.n_w;
  Eigen::Vector3d color_sum = Eigen::Vector3d::Zero();
  if (ref_rgb != nullptr) color_sum += Eigen::Vector3d(ref_rgb[0], ref_rgb[1], ref_rgb[2]);
  int color_count = ref_rgb != nullptr ? 1 : 0;
  std::vector<uint32_t> visible{ref_view};
  for (const Agreement& a : agreements) {
    point_sum += a.point;
    normal_sum += a.normal;
    if (a.rgb != nullptr) {
      color_sum += Eigen::Vector3d(a.rgb[0], a.rgb[1], a.rgb[2]);
      ++color_count;
    }
    visible.push_back(a.view);
  }
  const double count = static_cast<double>(agreements.size() + 1);
  cloud->points.push_back((point_sum / count).cast<float>());
  const double normal_length = normal_sum.norm();
  const Eigen::Vector3d normal =
      normal_length > 0 ? Eigen::Vector3d(normal_sum / normal_length) : ref.n_w;
  cloud->normals.push_back(normal.cast<float>());
  std::array<uint8_t, 3> color{128, 128, 128};
  if (color_count > 0) {
    for (int c = 0; c < 3; ++c) {
      color[c] =
          static_cast<uint8_t>(std::clamp(std::lround(color_sum[c] / color_count), 0L, 255L));
    }
  }
  cloud->colors.push_back(color);
  cloud->visibility.push_back(std::move(visible));
}

}  // namespace sdmvs::fusion_rule
