#include "sdmvs/render/point_splatter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "geometry/point_kd_tree.h"
#include "sdmvs/core/error.h"

namespace sdmvs {

void SplatOptions::Check() const {
  Require(point_size >= 0 && point_size <= 64,
          "point size " + std::to_string(point_size) + ": must be in 0..64 pixels (0 = auto)");
  Require(max_point_size >= 1 && max_point_size <= 64,
          "max point size " + std::to_string(max_point_size) + ": must be in 1..64 pixels");
}

double SplatImage::Coverage(const std::array<uint8_t, 3>& background) const {
  if (width <= 0 || height <= 0) return 0;
  size_t covered = 0;
  for (size_t i = 0; i + 2 < rgb.size(); i += 3) {
    if (rgb[i] != background[0] || rgb[i + 1] != background[1] || rgb[i + 2] != background[2]) {
      ++covered;
    }
  }
  return static_cast<double>(covered) / (static_cast<double>(width) * height);
}

double SplatSpacing(const PointCloud& cloud, size_t samples) {
  const size_t n = cloud.points.size();
  if (n < 2 || samples == 0) return 0;
  const geometry_internal::PointKdTree tree(cloud.points);
  const size_t count = std::min(n, samples);
  std::vector<double> distances;
  distances.reserve(count);
  std::vector<uint32_t> indices;
  std::vector<float> squared;
  for (size_t k = 0; k < count; ++k) {
    const size_t i = k * n / count;  // evenly through the cloud, deterministic
    if (tree.Knn(cloud.points[i], 2, &indices, &squared) < 2) continue;
    distances.push_back(std::sqrt(static_cast<double>(squared[1])));
  }
  if (distances.empty()) return 0;
  std::nth_element(distances.begin(), distances.begin() + distances.size() / 2, distances.end());
  return distances[distances.size() / 2];
}

SplatImage SplatPoints(const PointCloud& cloud, const Camera& camera, const SplatOptions& options) {
  options.Check();
  Require(camera.width > 0 && camera.height > 0 && camera.width <= 16384 && camera.height <= 16384,
          "render size " + std::to_string(camera.width) + "x" + std::to_string(camera.height) +
              ": must be 1..16384 pixels per side");
  SplatImage image;
  image.width = camera.width;
  image.height = camera.height;
  const size_t pixels = static_cast<size_t>(image.width) * image.height;
  image.rgb.resize(pixels * 3);
  for (size_t i = 0; i < pixels; ++i) {
    for (int c = 0; c < 3; ++c) image.rgb[3 * i + c] = options.background[c];
  }
  image.spacing = options.point_size > 0 ? 0 : SplatSpacing(cloud);
  std::vector<float> zbuffer(pixels, std::numeric_limits<float>::infinity());
  const double focal = 0.5 * (std::abs(camera.fx()) + std::abs(camera.fy()));
  const bool has_colors = cloud.colors.size() == cloud.points.size();
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3d Xc = camera.ToCamera(cloud.points[i].cast<double>());
    if (!(Xc.z() > 0) || !Xc.allFinite()) continue;
    const Eigen::Vector2d uv = camera.ProjectCamera(Xc);
    int size = options.point_size;
    if (size == 0) {
      const double footprint = image.spacing > 0 ? focal * image.spacing / Xc.z() : 1.0;
      size = static_cast<int>(std::ceil(1.5 * footprint));
      size = std::clamp(size, 1, options.max_point_size);
    }
    // The square [x0, x0 + size) x [y0, y0 + size) of pixels around the projection (pixel
    // u covers continuous coordinates [u, u + 1)); size 1 is the pixel the point falls in.
    const int x0 = static_cast<int>(std::floor(uv.x() - 0.5 * (size - 1)));
    const int y0 = static_cast<int>(std::floor(uv.y() - 0.5 * (size - 1)));
    if (x0 + size <= 0 || y0 + size <= 0 || x0 >= image.width || y0 >= image.height) continue;
    ++image.points_drawn;
    const float z = static_cast<float>(Xc.z());
    const std::array<uint8_t, 3> color =
        has_colors ? cloud.colors[i] : std::array<uint8_t, 3>{160, 160, 160};
    for (int y = std::max(0, y0); y < std::min(image.height, y0 + size); ++y) {
      for (int x = std::max(0, x0); x < std::min(image.width, x0 + size); ++x) {
        const size_t p = static_cast<size_t>(y) * image.width + x;
        if (!(z < zbuffer[p])) continue;
        zbuffer[p] = z;
        for (int c = 0; c < 3; ++c) image.rgb[3 * p + c] = color[c];
      }
    }
  }
  return image;
}

Camera FitCameraToCloud(const Camera& camera, const PointCloud& cloud, int width, int height,
                        double margin) {
  Require(width > 0 && height > 0, "render size must be positive");
  Require(margin >= 0 && margin < 0.5, "render margin must be in [0, 0.5)");
  std::vector<double> xs, ys;
  for (const Eigen::Vector3f& p : cloud.points) {
    const Eigen::Vector3d Xc = camera.ToCamera(p.cast<double>());
    if (!(Xc.z() > 0)) continue;
    // Normalised image coordinates: the fitted K maps them to the new frame.
    xs.push_back(Xc.x() / Xc.z());
    ys.push_back(Xc.y() / Xc.z());
  }
  Require(xs.size() >= 2, "no point of the cloud lies in front of the camera");
  auto percentile = [](std::vector<double>& v, double q) {
    const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[k];
  };
  const double x_lo = percentile(xs, 0.01), x_hi = percentile(xs, 0.99);
  const double y_lo = percentile(ys, 0.01), y_hi = percentile(ys, 0.99);
  const double span_x = std::max(x_hi - x_lo, 1e-9), span_y = std::max(y_hi - y_lo, 1e-9);
  // One focal length for both axes (square pixels), the larger span limiting.
  const double f = std::min(width * (1 - 2 * margin) / span_x, height * (1 - 2 * margin) / span_y);
  Camera fitted = camera;
  fitted.width = width;
  fitted.height = height;
  fitted.K = Eigen::Matrix3d::Identity();
  fitted.K(0, 0) = f;
  fitted.K(1, 1) = f;
  fitted.K(0, 2) = 0.5 * width - f * 0.5 * (x_lo + x_hi);
  fitted.K(1, 2) = 0.5 * height - f * 0.5 * (y_lo + y_hi);
  return fitted;
}

std::vector<uint8_t> EncodeRgbPng(int width, int height, const std::vector<uint8_t>& rgb) {
  Require(width > 0 && height > 0 && rgb.size() == static_cast<size_t>(width) * height * 3,
          "cannot encode an empty or inconsistent image as PNG");
  cv::Mat bgr(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const uint8_t* p = &rgb[3 * (static_cast<size_t>(y) * width + x)];
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(p[2], p[1], p[0]);
    }
  }
  std::vector<uchar> bytes;
  Require(cv::imencode(".png", bgr, bytes, {cv::IMWRITE_PNG_COMPRESSION, 9}), "PNG encoding failed");
  return bytes;
}

}  // namespace sdmvs
