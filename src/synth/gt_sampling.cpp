#include "synth/gt_sampling.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core/utility.hpp>

#include "sdmvs/core/error.h"
#include "synth/renderer.h"

namespace sdmvs::synth {

bool IsVisible(const SceneGeometry& geometry, const Camera& camera, const Eigen::Vector3d& X) {
  const Eigen::Vector3d Xc = camera.R * X + camera.t;
  if (!(Xc.z() > 0)) return false;
  const double x = camera.fx() * Xc.x() / Xc.z() + camera.cx();
  const double y = camera.fy() * Xc.y() / Xc.z() + camera.cy();
  if (!(x >= 0 && x < camera.width && y >= 0 && y < camera.height)) return false;
  Ray ray;
  ray.origin = camera.Center();
  ray.direction = X - ray.origin;  // the point sits at t = 1
  Hit hit;
  if (!geometry.Intersect(ray, &hit)) return false;
  return std::abs(hit.t - 1.0) <= kVisibilityTolerance;
}

SurfaceSamples SampleVisibleSurface(const SceneGeometry& geometry,
                                    const std::vector<Camera>& cameras, int count,
                                    int min_views, SplitMix64& rng) {
  SurfaceSamples out;
  const int64_t max_tries = 200 * static_cast<int64_t>(std::max(count, 1));
  // Candidates are drawn in sequence and tested in parallel batches, then accepted in draw
  // order: the result is independent of the number of threads.
  constexpr int kBatch = 8192;
  std::vector<SurfaceSample> batch(kBatch);
  std::vector<std::vector<int>> seen_by(kBatch);
  int64_t tries = 0;
  while (static_cast<int>(out.points.size()) < count && tries < max_tries) {
    for (SurfaceSample& s : batch) s = geometry.SampleSurface(rng);
    cv::parallel_for_(cv::Range(0, kBatch), [&](const cv::Range& range) {
      for (int k = range.start; k < range.end; ++k) {
        seen_by[k].clear();
        for (size_t c = 0; c < cameras.size(); ++c) {
          if (IsVisible(geometry, cameras[c], batch[k].position)) {
            seen_by[k].push_back(static_cast<int>(c));
          }
        }
      }
    });
    for (int k = 0; k < kBatch && static_cast<int>(out.points.size()) < count; ++k) {
      ++tries;
      if (static_cast<int>(seen_by[k].size()) < std::max(min_views, 1)) continue;
      const SurfaceSample& s = batch[k];
      Hit hit;
      hit.primitive = s.primitive;
      hit.position = s.position;
      hit.normal = s.normal;
      const Eigen::Vector3d colour = ShadedColour(geometry, hit);
      std::array<uint8_t, 3> rgb;
      for (int c = 0; c < 3; ++c) {
        rgb[c] =
            static_cast<uint8_t>(std::clamp(std::floor(255.0 * colour[c] + 0.5), 0.0, 255.0));
      }
      out.points.push_back(s.position);
      out.normals.push_back(s.normal);
      out.colors.push_back(rgb);
      out.labels.push_back(geometry.primitives[s.primitive].label);
      out.views.push_back(seen_by[k]);
    }
  }
  if (tries > 0) out.visible_area = geometry.TotalArea() * out.points.size() / tries;
  Require(static_cast<int>(out.points.size()) == count,
          "synthetic scene: found only " + std::to_string(out.points.size()) + " of " +
              std::to_string(count) + " surface points seen by >= " + std::to_string(min_views) +
              " views (the cameras see too little)");
  return out;
}

std::vector<SparsePoint> ToSparsePoints(const SurfaceSamples& samples) {
  std::vector<SparsePoint> points(samples.points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    points[i].xyz = samples.points[i];
    points[i].views = samples.views[i];
  }
  return points;
}

}  // namespace sdmvs::synth
