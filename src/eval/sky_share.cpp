#include "sdmvs/eval/sky_share.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "sdmvs/core/error.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/mvs/fusion/sky_mask.h"

namespace sdmvs {

void SkyShareOptions::Check() const {
  Require(min_value >= 0 && min_value <= 1, "sky min_value must be in [0, 1]");
  Require(max_saturation >= 0 && max_saturation <= 1, "sky max_saturation must be in [0, 1]");
  Require(far_percentile >= 0 && far_percentile <= 100, "sky far_percentile must be in [0, 100]");
}

std::string SkyShare::Describe() const {
  std::ostringstream out;
  out.precision(3);
  out << points << " points: " << sky_coloured_beyond << " (" << 100 * Share(sky_coloured_beyond)
      << " %) sky-coloured beyond the sparse far end; " << sky_coloured << " sky-coloured, "
      << beyond_sparse << " beyond the far end";
  if (gt_sky >= 0) {
    out << "; GT: " << gt_sky << " (" << 100 * Share(static_cast<size_t>(gt_sky))
        << " %) on sky pixels, " << gt_surface << " on surfaces";
  }
  return out.str();
}

std::vector<double> SparseFarDepths(const Model& model, double percentile) {
  std::vector<std::vector<double>> depths(model.views.size());
  for (const SparsePoint& point : model.points) {
    for (int v : point.views) {
      if (v < 0 || v >= static_cast<int>(model.views.size())) continue;
      const double z = model.views[v].camera.ToCamera(point.xyz).z();
      if (z > 0 && std::isfinite(z)) depths[v].push_back(z);
    }
  }
  std::vector<double> far(model.views.size(), 0.0);
  for (size_t v = 0; v < depths.size(); ++v) {
    std::vector<double>& z = depths[v];
    if (z.empty()) continue;
    std::sort(z.begin(), z.end());
    const double at = percentile / 100.0 * (z.size() - 1);
    const size_t lo = static_cast<size_t>(std::floor(at)), hi = std::min(lo + 1, z.size() - 1);
    far[v] = z[lo] + (at - lo) * (z[hi] - z[lo]);
  }
  return far;
}

SkyShare MeasureSkyShare(const Workspace& workspace, const PointCloud& cloud,
                         const std::string& gt_dir, const SkyShareOptions& options) {
  options.Check();
  const Model& model = workspace.model;
  const int n = static_cast<int>(model.views.size());
  // fused.ply.vis image index -> view index.
  std::vector<int> view_of_image(n, -1);
  for (int v = 0; v < n; ++v) {
    const int order = model.views[v].file_order >= 0 ? model.views[v].file_order : v;
    if (order < n) view_of_image[order] = v;
  }
  const std::vector<double> far = SparseFarDepths(model, options.far_percentile);
  std::vector<DenseMap> gt(n);
  if (!gt_dir.empty()) {
    for (int v = 0; v < n; ++v) {
      const std::string path = gt_dir + "/" + model.views[v].name + ".depth.bin";
      std::error_code ec;
      if (std::filesystem::exists(path, ec)) gt[v] = ReadDenseMap(path);
    }
  }
  SkyShare share;
  if (!gt_dir.empty()) share.gt_sky = share.gt_surface = 0;
  const bool colours = cloud.colors.size() == cloud.points.size();
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    if (i >= cloud.visibility.size() || cloud.visibility[i].empty()) continue;
    const uint32_t image = cloud.visibility[i][0];
    if (image >= static_cast<uint32_t>(n) || view_of_image[image] < 0) continue;
    const int v = view_of_image[image];
    ++share.points;
    const Camera& camera = model.views[v].camera;
    double z = 0;
    const Eigen::Vector2d uv = camera.Project(cloud.points[i].cast<double>(), &z);
    const bool sky =
        colours && IsSkyColour(cloud.colors[i], options.min_value, options.max_saturation);
    const bool beyond = far[v] > 0 && z > far[v];
    share.sky_coloured += sky;
    share.beyond_sparse += beyond;
    share.sky_coloured_beyond += sky && beyond;
    if (!gt[v].Empty()) {
      const int x = static_cast<int>(std::floor(uv.x() * gt[v].width / camera.width));
      const int y = static_cast<int>(std::floor(uv.y() * gt[v].height / camera.height));
      if (x < 0 || y < 0 || x >= gt[v].width || y >= gt[v].height) continue;
      (gt[v].At(x, y) > 0 ? share.gt_surface : share.gt_sky) += 1;
    }
  }
  return share;
}

}  // namespace sdmvs
