// Depth-map fusion (DESIGN §4): ACMMP's consistency rule over all views in order, with
// consumed-pixel marks so that each surface sample becomes one point.
#include "sdmvs/mvs/fusion.h"

#include <Eigen/Dense>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "sdmvs/core/error.h"
#include "sdmvs/core/image.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/util/atomic_file.h"

namespace sdmvs {
namespace {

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

  explicit ProjectionCache(const Camera& camera, int map_width, int map_height)
      : K(camera.K), K_inv(camera.K.inverse()), R(camera.R), R_t(camera.R.transpose()),
        t(camera.t), width(map_width), height(map_height) {}

  // World point of pixel (x, y) (its centre) at camera-z depth.
  Eigen::Vector3d PixelToWorld(int x, int y, double depth) const {
    const Eigen::Vector3d ray = K_inv * Eigen::Vector3d(x + 0.5, y + 0.5, 1.0);
    return R_t * (ray * (depth / ray.z()) - t);
  }
};

std::string FormatDouble(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// An empty depth map marks a view without maps: it has no pixels and is nobody's source.
void CheckView(const FusionView& view, size_t index) {
  if (view.depth.Empty()) return;
  const std::string what = "fusion view " + std::to_string(index);
  Require(view.depth.channels == 1 && view.depth.width > 0 && view.depth.height > 0,
          what + ": depth map must have 1 channel and a positive size");
  Require(view.normal.width == view.depth.width && view.normal.height == view.depth.height &&
              view.normal.channels == 3,
          what + ": normal map must have 3 channels and the depth map's size (" +
              std::to_string(view.depth.width) + "x" + std::to_string(view.depth.height) + ")");
  Require(view.depth.data.size() == static_cast<size_t>(view.depth.width) * view.depth.height,
          what + ": depth map data size does not match its header");
  Require(view.normal.data.size() ==
              static_cast<size_t>(view.normal.width) * view.normal.height * 3,
          what + ": normal map data size does not match its header");
  Require(view.rgb.empty() ||
              view.rgb.size() == static_cast<size_t>(view.depth.width) * view.depth.height * 3,
          what + ": colour image size does not match the depth map");
}

}  // namespace

void FusionOptions::Check() const {
  Require(min_consistent >= 1 && min_consistent <= 64,
          "--Fusion.min_consistent " + std::to_string(min_consistent) + ": must be in 1..64");
  Require(std::isfinite(max_reproj_error) && max_reproj_error > 0,
          "--Fusion.max_reproj_error " + FormatDouble(max_reproj_error) +
              ": must be a positive number of pixels");
  Require(std::isfinite(max_depth_diff) && max_depth_diff > 0 && max_depth_diff < 1,
          "--Fusion.max_depth_diff " + FormatDouble(max_depth_diff) +
              ": must be a relative difference in (0, 1)");
  Require(std::isfinite(max_normal_error) && max_normal_error > 0 && max_normal_error <= 180,
          "--Fusion.max_normal_error " + FormatDouble(max_normal_error) +
              ": must be an angle in (0, 180] degrees");
  Require(input_type == "geometric" || input_type == "photometric",
          "--Fusion.input_type '" + input_type + "': allowed values are geometric, photometric");
  Require(max_image_size >= 0,
          "--Fusion.max_image_size " + std::to_string(max_image_size) + ": must be >= 0");
}

void FusionOptions::Print() const {
  std::cout << "[Fusion]\n"
            << "  min_consistent = " << min_consistent << "\n"
            << "  max_reproj_error = " << max_reproj_error << "\n"
            << "  max_depth_diff = " << max_depth_diff << "\n"
            << "  max_normal_error = " << max_normal_error << "\n"
            << "  input_type = " << input_type << "\n"
            << "  max_image_size = " << max_image_size << "\n";
}

void CropToBox(PointCloud* cloud, const Eigen::Vector3f& min, const Eigen::Vector3f& max) {
  size_t kept = 0;
  for (size_t i = 0; i < cloud->points.size(); ++i) {
    const Eigen::Vector3f& p = cloud->points[i];
    if ((p.array() < min.array()).any() || (p.array() > max.array()).any()) continue;
    cloud->points[kept] = p;
    if (!cloud->normals.empty()) cloud->normals[kept] = cloud->normals[i];
    if (!cloud->colors.empty()) cloud->colors[kept] = cloud->colors[i];
    if (!cloud->visibility.empty()) cloud->visibility[kept] = std::move(cloud->visibility[i]);
    ++kept;
  }
  cloud->points.resize(kept);
  if (!cloud->normals.empty()) cloud->normals.resize(kept);
  if (!cloud->colors.empty()) cloud->colors.resize(kept);
  if (!cloud->visibility.empty()) cloud->visibility.resize(kept);
}

PointCloud FuseDepthMaps(const std::vector<FusionView>& views, const std::vector<Problem>& problems,
                         const FusionOptions& options) {
  options.Check();
  Require(problems.size() == views.size(),
          "fusion: " + std::to_string(problems.size()) + " problems for " +
              std::to_string(views.size()) + " views");
  for (size_t i = 0; i < views.size(); ++i) {
    CheckView(views[i], i);
    for (int s : problems[i].srcs) {
      Require(s >= 0 && static_cast<size_t>(s) < views.size(),
              "fusion: view " + std::to_string(i) + " names source " + std::to_string(s) +
                  ", but there are " + std::to_string(views.size()) + " views");
    }
  }

  std::vector<ProjectionCache> cameras;
  cameras.reserve(views.size());
  for (const FusionView& view : views) {
    cameras.emplace_back(view.camera, view.depth.width, view.depth.height);
  }
  std::vector<std::vector<uint8_t>> consumed(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    consumed[i].assign(static_cast<size_t>(views[i].depth.width) * views[i].depth.height, 0);
  }

  const double cos_max_normal_error = std::cos(options.max_normal_error * kPi / 180.0);
  const double max_reproj_sq = options.max_reproj_error * options.max_reproj_error;

  struct Match {
    int view;
    size_t pixel;
    Eigen::Vector3d point;
    Eigen::Vector3d normal;
  };
  std::vector<Match> matches;

  PointCloud cloud;
  for (size_t ref = 0; ref < views.size(); ++ref) {
    const FusionView& rv = views[ref];
    if (rv.depth.Empty()) continue;
    const ProjectionCache& rc = cameras[ref];
    const int width = rv.depth.width;
    const int height = rv.depth.height;
    const float* ref_depth = rv.depth.Plane(0);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const size_t ref_pixel = static_cast<size_t>(y) * width + x;
        const double depth = ref_depth[ref_pixel];
        if (!(depth > 0) || !std::isfinite(depth) || consumed[ref][ref_pixel]) continue;
        const Eigen::Vector3d X = rc.PixelToWorld(x, y, depth);
        const Eigen::Vector3d n_c(rv.normal.At(x, y, 0), rv.normal.At(x, y, 1),
                                  rv.normal.At(x, y, 2));
        const double n_norm = n_c.norm();
        if (!(n_norm > 0) || !std::isfinite(n_norm)) continue;
        const Eigen::Vector3d n_w = rc.R_t * (n_c / n_norm);
        const Eigen::Vector2d ref_centre(x + 0.5, y + 0.5);

        matches.clear();
        for (int s : problems[ref].srcs) {
          if (static_cast<size_t>(s) == ref) continue;
          const FusionView& sv = views[s];
          if (sv.depth.Empty()) continue;
          const ProjectionCache& sc = cameras[s];
          const Eigen::Vector3d xs_cam = sc.R * X + sc.t;
          if (!(xs_cam.z() > 0)) continue;
          const Eigen::Vector3d xs_img = sc.K * xs_cam;
          const double u = xs_img.x() / xs_img.z();
          const double v = xs_img.y() / xs_img.z();
          if (!(u >= 0 && v >= 0 && u < sc.width && v < sc.height)) continue;
          const int sx = static_cast<int>(std::floor(u));
          const int sy = static_cast<int>(std::floor(v));
          const size_t src_pixel = static_cast<size_t>(sy) * sc.width + sx;
          if (consumed[s][src_pixel]) continue;
          const double src_depth = sv.depth.Plane(0)[src_pixel];
          if (!(src_depth > 0) || !std::isfinite(src_depth)) continue;

          // Back to the reference: where the source thinks the surface is.
          const Eigen::Vector3d Xs = sc.PixelToWorld(sx, sy, src_depth);
          const Eigen::Vector3d xr_cam = rc.R * Xs + rc.t;
          if (!(xr_cam.z() > 0)) continue;
          const Eigen::Vector3d xr_img = rc.K * xr_cam;
          const Eigen::Vector2d xr(xr_img.x() / xr_img.z(), xr_img.y() / xr_img.z());
          if (!((xr - ref_centre).squaredNorm() < max_reproj_sq)) continue;
          if (!(std::abs(xr_cam.z() - depth) / depth < options.max_depth_diff)) continue;

          const Eigen::Vector3d ns_c(sv.normal.At(sx, sy, 0), sv.normal.At(sx, sy, 1),
                                     sv.normal.At(sx, sy, 2));
          const double ns_norm = ns_c.norm();
          if (!(ns_norm > 0) || !std::isfinite(ns_norm)) continue;
          const Eigen::Vector3d ns_w = sc.R_t * (ns_c / ns_norm);
          if (!(n_w.dot(ns_w) > cos_max_normal_error)) continue;
          matches.push_back({s, src_pixel, Xs, ns_w});
        }
        if (static_cast<int>(matches.size()) < options.min_consistent) continue;

        Eigen::Vector3d point_sum = X;
        Eigen::Vector3d normal_sum = n_w;
        Eigen::Vector3d color_sum = Eigen::Vector3d::Zero();
        const bool with_color = !rv.rgb.empty();
        if (with_color) {
          color_sum += Eigen::Vector3d(rv.rgb[3 * ref_pixel], rv.rgb[3 * ref_pixel + 1],
                                       rv.rgb[3 * ref_pixel + 2]);
        }
        int color_count = with_color ? 1 : 0;
        std::vector<uint32_t> visible{static_cast<uint32_t>(ref)};
        for (const Match& m : matches) {
          point_sum += m.point;
          normal_sum += m.normal;
          const std::vector<uint8_t>& rgb = views[m.view].rgb;
          if (!rgb.empty()) {
            color_sum +=
                Eigen::Vector3d(rgb[3 * m.pixel], rgb[3 * m.pixel + 1], rgb[3 * m.pixel + 2]);
            ++color_count;
          }
          visible.push_back(static_cast<uint32_t>(m.view));
          consumed[m.view][m.pixel] = 1;
        }
        consumed[ref][ref_pixel] = 1;

        const double count = static_cast<double>(matches.size() + 1);
        cloud.points.push_back((point_sum / count).cast<float>());
        const double normal_length = normal_sum.norm();
        const Eigen::Vector3d normal =
            normal_length > 0 ? Eigen::Vector3d(normal_sum / normal_length) : n_w;
        cloud.normals.push_back(normal.cast<float>());
        std::array<uint8_t, 3> color{128, 128, 128};
        if (color_count > 0) {
          for (int c = 0; c < 3; ++c) {
            color[c] = static_cast<uint8_t>(
                std::clamp(std::lround(color_sum[c] / color_count), 0L, 255L));
          }
        }
        cloud.colors.push_back(color);
        cloud.visibility.push_back(std::move(visible));
      }
    }
  }
  return cloud;
}

namespace {

// Loads one view's maps and colours at the maps' resolution. Views without sources may have
// no maps (the depth stage had nothing to match them against); they come back empty.
FusionView LoadFusionView(const Workspace& workspace, int index, const FusionOptions& options) {
  FusionView view;
  const View& model_view = workspace.model.views[index];
  const std::string depth_path = workspace.DepthMapPath(index, options.input_type);
  const std::string normal_path = workspace.NormalMapPath(index, options.input_type);
  if (!std::filesystem::exists(depth_path)) {
    if (workspace.problems[index].srcs.empty()) return view;
    std::string hint = "run 'sdmvs depth' first";
    if (options.input_type == "geometric" &&
        std::filesystem::exists(workspace.DepthMapPath(index, "photometric"))) {
      hint = "only photometric maps exist: use --Fusion.input_type photometric";
    }
    throw Error("fusion: missing depth map " + depth_path + " (" + hint + ")");
  }
  Require(std::filesystem::exists(normal_path),
          "fusion: missing normal map " + normal_path + " (run 'sdmvs depth' first)");
  view.depth = ReadDenseMap(depth_path);
  view.normal = ReadDenseMap(normal_path);
  Require(view.depth.channels == 1, "fusion: " + depth_path + " has " +
                                        std::to_string(view.depth.channels) +
                                        " channels, expected 1");
  Require(view.normal.channels == 3 && view.normal.width == view.depth.width &&
              view.normal.height == view.depth.height,
          "fusion: " + normal_path + " is " + std::to_string(view.normal.width) + "x" +
              std::to_string(view.normal.height) + "x" + std::to_string(view.normal.channels) +
              ", expected " + std::to_string(view.depth.width) + "x" +
              std::to_string(view.depth.height) + "x3 like " + depth_path);
  view.camera = model_view.camera.Resized(view.depth.width, view.depth.height);
  Image image = LoadImage(model_view.path);
  if (image.width != view.depth.width || image.height != view.depth.height) {
    image = ResizeImage(image, view.depth.width, view.depth.height);
  }
  view.rgb = std::move(image.rgb);
  return view;
}

}  // namespace

uint64_t EstimateFusionHostBytes(const Workspace& workspace, const FusionOptions& options) {
  uint64_t maps = 0, pixels = 0, decode = 0;
  for (const View& view : workspace.model.views) {
    const uint64_t n = static_cast<uint64_t>(view.camera.width) * view.camera.height;
    pixels += n;
    // depth (1 float), normal (3 floats), RGB (3 bytes) and the consumed mark (1 byte).
    maps += n * (4 + 12 + 3 + 1);
    // A loader thread decodes one image at a time: gray float, RGB and OpenCV's float copy.
    decode = std::max(decode, n * (4 + 3 + 16));
  }
  // Each point consumes its reference pixel and >= min_consistent source pixels, so there are
  // at most pixels / (min_consistent + 1) points. Per point: position, normal, colour and the
  // visibility list (vector + heap block) with growth slack 2x, then the PLY and .vis bytes.
  const uint64_t max_points = pixels / (options.min_consistent + 1);
  const uint64_t per_point = 2 * (12 + 12 + 3 + 24) + 32 + 27 + 8 + 4 * (options.min_consistent + 1);
  return maps + 4 * decode + max_points * per_point;
}

FusionReport RunFusion(const Workspace& workspace, const FusionOptions& options, bool overwrite) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  FusionReport report;
  report.path = workspace.FusedPath();
  if (!overwrite && std::filesystem::exists(report.path)) {
    try {
      report.num_points = ReadPly(report.path).points.size();
      const std::string vis = report.path + ".vis";
      if (report.num_points == 0 ||
          (std::filesystem::exists(vis) && ReadPlyVisibility(vis).size() == report.num_points)) {
        std::cout << "fusion: " << report.path
                  << " exists, skipped (use --overwrite to redo it)\n";
        return report;
      }
      std::cout << "fusion: " << vis << " is missing or does not match, fusing again\n";
    } catch (const Error& e) {
      std::cout << "fusion: " << report.path << " is unreadable, fusing again (" << e.what()
                << ")\n";
    }
  }

  // Before reading every map: the output folder must take the cloud.
  CheckFolderWritable(workspace.output_root);
  const int num_views = static_cast<int>(workspace.model.views.size());
  Require(static_cast<int>(workspace.problems.size()) == num_views,
          "fusion: the workspace has " + std::to_string(workspace.problems.size()) +
              " problems for " + std::to_string(num_views) + " views");
  std::vector<FusionView> views(num_views);

  // Reading and decoding is independent per view; a few threads hide the disk and decoder.
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int num_threads = std::max(1, std::min({num_views, 4, cores}));
  std::atomic<int> next{0};
  std::mutex error_mutex;
  std::exception_ptr first_error;
  auto worker = [&]() {
    for (int i = next++; i < num_views; i = next++) {
      try {
        views[i] = LoadFusionView(workspace, i, options);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!first_error) first_error = std::current_exception();
        next = num_views;
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < num_threads; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& thread : threads) thread.join();
  if (first_error) std::rethrow_exception(first_error);

  PointCloud cloud = FuseDepthMaps(views, workspace.problems, options);
  if (workspace.has_roi) CropToBox(&cloud, workspace.roi_min.cast<float>(), workspace.roi_max.cast<float>());
  // fused.ply and fused.ply.vis together; a stale .vis would not match an empty cloud.
  WritePlyVisibility(report.path, cloud);
  if (cloud.points.empty()) std::filesystem::remove(report.path + ".vis");
  report.num_points = cloud.points.size();
  report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace sdmvs
