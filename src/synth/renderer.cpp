#include "synth/renderer.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core/utility.hpp>

namespace sdmvs::synth {

Ray PixelRay(const Camera& camera, double x, double y) {
  const Eigen::Vector3d d_cam((x - camera.cx()) / camera.fx(), (y - camera.cy()) / camera.fy(),
                              1.0);
  Ray ray;
  ray.origin = camera.Center();
  ray.direction = camera.R.transpose() * d_cam;
  return ray;
}

Eigen::Vector3d SkyColour(const Eigen::Vector3d& direction) {
  const Eigen::Vector3d horizon(0.90, 0.92, 0.96), zenith(0.72, 0.80, 0.94);
  // Elevation as sin(angle above the horizon); z is up.
  const double up = std::clamp(direction.normalized().z(), 0.0, 1.0);
  const double t = std::sqrt(up);
  return (1 - t) * horizon + t * zenith;
}

Eigen::Vector3d ShadedColour(const SceneGeometry& geometry, const Hit& hit,
                             const Lighting& lighting) {
  const Primitive& p = geometry.primitives[hit.primitive];
  const Eigen::Vector3d albedo = Albedo(geometry.materials[p.material], hit.position);
  const double shade =
      lighting.ambient + lighting.diffuse * std::max(0.0, hit.normal.dot(lighting.to_light));
  return albedo * shade;
}

namespace {

// Colour (box filter over s x s sub-pixel rays) and centre-ray GT of pixel (u, v).
void RenderPixel(const SceneGeometry& geometry, const Camera& camera, int s,
                 const Lighting& lighting, int u, int v, SynthView* view) {
  const double inv_s = 1.0 / s;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int j = 0; j < s; ++j) {
    for (int i = 0; i < s; ++i) {
      Hit hit;
      const Ray ray = PixelRay(camera, u + (i + 0.5) * inv_s, v + (j + 0.5) * inv_s);
      if (geometry.Intersect(ray, &hit)) {
        sum += ShadedColour(geometry, hit, lighting);
      } else if (geometry.open_sky) {
        sum += SkyColour(ray.direction);
      }
    }
  }
  const Eigen::Vector3d colour = sum * (inv_s * inv_s);
  const size_t index = static_cast<size_t>(v) * camera.width + u;
  for (int c = 0; c < 3; ++c) {
    view->rgb[3 * index + c] =
        static_cast<uint8_t>(std::clamp(std::floor(255.0 * colour[c] + 0.5), 0.0, 255.0));
  }
  const Ray centre_ray = PixelRay(camera, u + 0.5, v + 0.5);
  Hit hit;
  if (!geometry.Intersect(centre_ray, &hit)) return;
  view->depth.At(u, v) = static_cast<float>(hit.t);
  Eigen::Vector3d n_cam = camera.R * hit.normal;
  if (n_cam.dot(camera.R * centre_ray.direction) > 0) n_cam = -n_cam;
  for (int c = 0; c < 3; ++c) view->normal.At(u, v, c) = static_cast<float>(n_cam[c]);
  view->labels[index] = geometry.primitives[hit.primitive].label;
}

}  // namespace

SynthView RenderView(const SceneGeometry& geometry, const Camera& camera, int supersample,
                     const Lighting& lighting) {
  const int w = camera.width, h = camera.height, s = std::max(1, supersample);
  SynthView view;
  view.camera = camera;
  view.rgb.assign(static_cast<size_t>(w) * h * 3, 0);
  view.depth = DenseMap(w, h, 1, 0.0f);
  view.normal = DenseMap(w, h, 3, 0.0f);
  view.labels.assign(static_cast<size_t>(w) * h, 0);
  // Rows in parallel: every pixel is computed independently and written once, so the result
  // does not depend on the number of threads.
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      for (int u = 0; u < w; ++u) RenderPixel(geometry, camera, s, lighting, u, v, &view);
    }
  });
  return view;
}

}  // namespace sdmvs::synth
