// Reliable pixels: SIFT matches between the reference and its sources that the known
// epipolar geometry confirms.
#include "sdmvs/mvs/em/reliable_pixels.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

// SIFT's contrast threshold is absolute (0.04 of the full intensity range), so a dark image
// yields almost no keypoints: the walnut's images (median gray 24, 99th percentile 80) gave 15
// keypoints per view and 2 reliable pixels per reference view, too few for an M-step. When
// the gray range between the 0.5th and 99.5th percentiles spans less than half of 0..255, it is
// stretched to 0..255 first (measured on the walnut at 320 px: 152 keypoints instead of 15,
// 25 ratio-test matches per pair instead of 8). Images with a wider range are left alone: stretching those
// only lifts weak, unstable extrema over the threshold.
cv::Mat StretchedGray(const Image& image) {
  const size_t n = static_cast<size_t>(image.width) * image.height;
  std::vector<float> sorted(image.gray.begin(), image.gray.begin() + n);
  float low = 0, high = 255;
  if (n > 0) {
    const size_t k_low = n / 200, k_high = n - 1 - n / 200;
    std::nth_element(sorted.begin(), sorted.begin() + k_low, sorted.end());
    low = sorted[k_low];
    std::nth_element(sorted.begin(), sorted.begin() + k_high, sorted.end());
    high = sorted[k_high];
  }
  const bool stretch = high - low > 1.0f && high - low < 127.5f;
  const float scale = stretch ? 255.0f / (high - low) : 1.0f, offset = stretch ? low : 0.0f;
  cv::Mat gray(image.height, image.width, CV_8UC1);
  for (int y = 0; y < image.height; ++y) {
    uint8_t* row = gray.ptr<uint8_t>(y);
    for (int x = 0; x < image.width; ++x) {
      const float v = image.gray[static_cast<size_t>(y) * image.width + x];
      row[x] = cv::saturate_cast<uint8_t>((v - offset) * scale);
    }
  }
  return gray;
}

// OpenCV puts pixel centres on integers, COLMAP at +0.5; but OpenCV 4.6's SIFT finds its
// keypoints on the image upsampled 2x (cv::resize, half-pixel centres) and halves their
// coordinates without undoing that resize's -0.25 px shift, so its pt sits 0.25 px past
// OpenCV's own convention (measured on rendered blobs: pt = centre - 0.25 in COLMAP terms, the
// same in every octave). Later OpenCV versions offer enable_precise_upscale; 4.6 has none.
constexpr double kSiftToContinuous = 0.25;

Eigen::Vector2d ToContinuous(const cv::Point2f& pt) {
  return Eigen::Vector2d(pt.x + kSiftToContinuous, pt.y + kSiftToContinuous);
}

void CheckSize(int width, int height, const Camera& camera, const std::string& what) {
  Require(width == camera.width && height == camera.height,
          "ReliablePixels: " + what + " image is " + std::to_string(width) + "x" +
              std::to_string(height) + " but its camera is " + std::to_string(camera.width) +
              "x" + std::to_string(camera.height));
}

void CheckGray(const Image& image, const std::string& what) {
  Require(image.gray.size() == static_cast<size_t>(image.width) * image.height,
          what + " image has " + std::to_string(image.gray.size()) + " gray values for " +
              std::to_string(image.width) + "x" + std::to_string(image.height) + " pixels");
}

// The descriptors as OpenCV's matcher takes them (a view of the floats, no copy).
cv::Mat DescriptorMatrix(const SiftFeatures& features) {
  if (features.points.empty()) return cv::Mat();
  return cv::Mat(static_cast<int>(features.points.size()), features.descriptor_size, CV_32F,
                 const_cast<float*>(features.descriptors.data()));
}

}  // namespace

SiftFeatures DetectSiftFeatures(const Image& image, int max_features) {
  Require(image.width > 0 && image.height > 0, "DetectSiftFeatures: empty image");
  CheckGray(image, "DetectSiftFeatures:");
  Require(max_features >= 1, "DetectSiftFeatures: max_features must be >= 1");
  const cv::Mat gray = StretchedGray(image);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(max_features);
  sift->detectAndCompute(gray, cv::noArray(), keypoints, descriptors);
  SiftFeatures features;
  features.width = image.width;
  features.height = image.height;
  for (const cv::KeyPoint& keypoint : keypoints) features.points.push_back(ToContinuous(keypoint.pt));
  features.descriptor_size = sift->descriptorSize();
  if (!keypoints.empty()) {
    Require(descriptors.type() == CV_32F && descriptors.rows == static_cast<int>(keypoints.size()) &&
                descriptors.cols == features.descriptor_size,
            "DetectSiftFeatures: OpenCV returned descriptors of an unexpected shape");
    const cv::Mat rows = descriptors.isContinuous() ? descriptors : descriptors.clone();
    features.descriptors.assign(rows.ptr<float>(0), rows.ptr<float>(0) + rows.total());
  }
  return features;
}

std::vector<Eigen::Vector2d> DetectSiftKeypoints(const Image& image, int max_features) {
  return DetectSiftFeatures(image, max_features).points;
}

Eigen::Matrix3d FundamentalMatrix(const Camera& ref, const Camera& src) {
  const Eigen::Matrix3d R = src.R * ref.R.transpose();
  const Eigen::Vector3d t = src.t - R * ref.t;
  Eigen::Matrix3d t_cross;
  t_cross << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  return src.K.inverse().transpose() * t_cross * R * ref.K.inverse();
}

double SampsonDistance(const Eigen::Matrix3d& F, const Eigen::Vector2d& x_ref,
                       const Eigen::Vector2d& x_src) {
  const Eigen::Vector3d r = x_ref.homogeneous();
  const Eigen::Vector3d s = x_src.homogeneous();
  const Eigen::Vector3d line_src = F * r;
  const Eigen::Vector3d line_ref = F.transpose() * s;
  const double algebraic = s.dot(line_src);
  const double norm2 = line_src.head<2>().squaredNorm() + line_ref.head<2>().squaredNorm();
  if (!(norm2 > 0)) return algebraic == 0 ? 0 : std::numeric_limits<double>::infinity();
  return std::abs(algebraic) / std::sqrt(norm2);
}

double EpipolarDistance(const Eigen::Matrix3d& F, const Eigen::Vector2d& x_ref,
                        const Eigen::Vector2d& x_src) {
  const Eigen::Vector3d line = F * x_ref.homogeneous();
  const double norm = line.head<2>().norm();
  const double algebraic = x_src.homogeneous().dot(line);
  if (!(norm > 0)) return algebraic == 0 ? 0 : std::numeric_limits<double>::infinity();
  return std::abs(algebraic) / norm;
}

std::vector<ReliableMatch> ReliableMatches(const Image& ref, const Camera& ref_cam,
                                           const std::vector<const Image*>& sources,
                                           const std::vector<Camera>& src_cams,
                                           const EmOptions& options) {
  options.Check();
  Require(sources.size() == src_cams.size(),
          "ReliablePixels: " + std::to_string(sources.size()) + " source images but " +
              std::to_string(src_cams.size()) + " source cameras");
  CheckSize(ref.width, ref.height, ref_cam, "reference");
  CheckGray(ref, "ReliablePixels: reference");
  for (size_t j = 0; j < sources.size(); ++j) {
    Require(sources[j] != nullptr, "ReliablePixels: source " + std::to_string(j) + " is null");
    CheckSize(sources[j]->width, sources[j]->height, src_cams[j], "source " + std::to_string(j));
    CheckGray(*sources[j], "ReliablePixels: source " + std::to_string(j));
  }
  const SiftFeatures ref_features = DetectSiftFeatures(ref, options.max_features);
  std::vector<SiftFeatures> src_features;
  std::vector<const SiftFeatures*> src_pointers;
  src_features.reserve(sources.size());
  for (const Image* source : sources) {
    src_features.push_back(DetectSiftFeatures(*source, options.max_features));
    src_pointers.push_back(&src_features.back());
  }
  return ReliableMatches(ref_features, ref_cam, src_pointers, src_cams, options);
}

std::vector<ReliableMatch> ReliableMatches(const SiftFeatures& ref, const Camera& ref_cam,
                                           const std::vector<const SiftFeatures*>& sources,
                                           const std::vector<Camera>& src_cams,
                                           const EmOptions& options) {
  options.Check();
  Require(sources.size() == src_cams.size(),
          "ReliablePixels: " + std::to_string(sources.size()) + " source feature sets but " +
              std::to_string(src_cams.size()) + " source cameras");
  CheckSize(ref.width, ref.height, ref_cam, "reference");
  for (size_t j = 0; j < sources.size(); ++j) {
    Require(sources[j] != nullptr, "ReliablePixels: source " + std::to_string(j) + " is null");
    CheckSize(sources[j]->width, sources[j]->height, src_cams[j], "source " + std::to_string(j));
  }
  std::vector<ReliableMatch> matches;
  if (ref.points.empty()) return matches;
  const cv::Mat ref_descriptors = DescriptorMatrix(ref);
  cv::BFMatcher matcher(cv::NORM_L2);
  for (size_t j = 0; j < sources.size(); ++j) {
    const SiftFeatures& src = *sources[j];
    // The ratio test needs a second-best neighbour.
    if (src.points.size() < 2) continue;
    std::vector<std::vector<cv::DMatch>> knn;
    matcher.knnMatch(ref_descriptors, DescriptorMatrix(src), knn, 2);
    const Eigen::Matrix3d F = FundamentalMatrix(ref_cam, src_cams[j]);
    for (const std::vector<cv::DMatch>& pair : knn) {
      if (pair.size() < 2 || !(pair[0].distance < options.sift_ratio * pair[1].distance)) continue;
      ReliableMatch match;
      match.x_ref = ref.points[pair[0].queryIdx];
      match.x_src = src.points[pair[0].trainIdx];
      match.source = static_cast<int>(j);
      match.sampson_px = SampsonDistance(F, match.x_ref, match.x_src);
      if (match.sampson_px <= options.max_sampson_px) matches.push_back(match);
    }
  }
  return matches;
}

std::vector<Eigen::Vector2i> ReliablePixels(const std::vector<ReliableMatch>& matches, int width,
                                            int height) {
  std::vector<Eigen::Vector2i> pixels;
  for (const ReliableMatch& match : matches) {
    const double fx = std::floor(match.x_ref.x());
    const double fy = std::floor(match.x_ref.y());
    if (fx < 0 || fy < 0 || fx >= width || fy >= height) continue;
    pixels.emplace_back(static_cast<int>(fx), static_cast<int>(fy));
  }
  auto row_major = [](const Eigen::Vector2i& a, const Eigen::Vector2i& b) {
    return a.y() != b.y() ? a.y() < b.y() : a.x() < b.x();
  };
  std::sort(pixels.begin(), pixels.end(), row_major);
  pixels.erase(std::unique(pixels.begin(), pixels.end()), pixels.end());
  return pixels;
}

std::vector<Eigen::Vector2i> ReliablePixels(const Image& ref, const Camera& ref_cam,
                                            const std::vector<const Image*>& sources,
                                            const std::vector<Camera>& src_cams,
                                            const EmOptions& options) {
  return ReliablePixels(ReliableMatches(ref, ref_cam, sources, src_cams, options), ref.width,
                        ref.height);
}

}  // namespace sdmvs
