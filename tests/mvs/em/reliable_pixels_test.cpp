// Reliable pixels: the epipolar tests on synthetic cameras (against an independent gold-standard
// triangulation), SIFT matches on a real Middlebury pair (known cameras) and on the synthetic
// renderer (ground-truth depth).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "sdmvs/core/error.h"
#include "sdmvs/io/colmap_model.h"
#include "sdmvs/mvs/em/reliable_pixels.h"
#include "sdmvs/synth/synthetic_scene.h"
#include "test_support.h"

namespace sdmvs {
namespace {

Camera MakeCamera(const Eigen::Vector3d& center, const Eigen::Vector3d& axis, double angle) {
  Camera cam;
  cam.width = 640;
  cam.height = 480;
  cam.K << 500, 0, 320, 0, 520, 240, 0, 0, 1;
  cam.R = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  cam.t = -cam.R * center;
  return cam;
}

// Gold standard: the smallest total squared displacement of the two points that makes them the
// projections of one 3-D point (Gauss-Newton over the point, numeric Jacobian), pixels.
double GoldStandardDistance(const Camera& a, const Camera& b, const Eigen::Vector2d& xa,
                            const Eigen::Vector2d& xb, Eigen::Vector3d X) {
  auto residual = [&](const Eigen::Vector3d& P) {
    Eigen::Vector4d r;
    r << a.Project(P) - xa, b.Project(P) - xb;
    return r;
  };
  for (int it = 0; it < 50; ++it) {
    Eigen::Matrix<double, 4, 3> J;
    const Eigen::Vector4d r = residual(X);
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[k] = 1e-6;
      J.col(k) = (residual(X + d) - residual(X - d)) / 2e-6;
    }
    X -= (J.transpose() * J).ldlt().solve(J.transpose() * r);
  }
  return residual(X).norm();
}

TEST(ReliablePixels, SampsonDistanceOfExactAndShiftedCorrespondences) {
  const Camera ref = MakeCamera({0, 0, 0}, {0, 1, 0}, 0.0);
  const Camera src = MakeCamera({0.8, 0.1, 0.05}, {0.1, 1, 0.05}, -0.15);
  const Eigen::Matrix3d F = FundamentalMatrix(ref, src);
  const Eigen::Vector3d points[] = {{0.2, -0.1, 5}, {-0.6, 0.4, 4}, {0.9, 0.7, 7}};
  for (const Eigen::Vector3d& X : points) {
    const Eigen::Vector2d xr = ref.Project(X), xs = src.Project(X);
    EXPECT_LT(SampsonDistance(F, xr, xs), 1e-9);
    EXPECT_LT(EpipolarDistance(F, xr, xs), 1e-9);
    // 5 px perpendicular to the epipolar line in the source.
    const Eigen::Vector3d line = F * xr.homogeneous();
    const Eigen::Vector2d shifted = xs + 5 * line.head<2>().normalized();
    EXPECT_NEAR(EpipolarDistance(F, xr, shifted), 5, 1e-9);
    const double sampson = SampsonDistance(F, xr, shifted);
    // The displacement is shared by both images, ~5/sqrt(2) for cameras like these; far above
    // the 2 px threshold either way.
    EXPECT_GT(sampson, 3.0);
    EXPECT_LE(sampson, 5.0 + 1e-9);
    EXPECT_NEAR(sampson, GoldStandardDistance(ref, src, xr, shifted, X), 0.02 * sampson);
    // Along the epipolar line it stays consistent.
    const Eigen::Vector2d along = xs + 5 * Eigen::Vector2d(-line.y(), line.x()).normalized();
    EXPECT_LT(SampsonDistance(F, xr, along), 1e-9);
  }
}

// Gaussian blobs at known continuous positions (random sub-pixel offsets, several sizes so
// several octaves): every keypoint must sit on its blob's centre. This pins the conversion of
// OpenCV's keypoint coordinates to COLMAP's: +0.5 or +0 would leave a 0.25 px bias per axis.
TEST(ReliablePixels, SiftKeypointsAreInContinuousCoordinates) {
  const int width = 240, height = 180;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector3d> blobs;  // x, y, sigma
  for (int gy = 0; gy < 3; ++gy) {
    for (int gx = 0; gx < 4; ++gx) {
      blobs.emplace_back(30 + 60 * gx + 4 * u(rng), 30 + 60 * gy + 4 * u(rng), 2.5 + 3 * u(rng));
    }
  }
  Image image;
  image.width = width;
  image.height = height;
  image.gray.resize(static_cast<size_t>(width) * height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      double value = 40;
      for (const Eigen::Vector3d& b : blobs) {
        const double r2 = Eigen::Vector2d(x + 0.5 - b.x(), y + 0.5 - b.y()).squaredNorm();
        value += 180 * std::exp(-r2 / (2 * b.z() * b.z()));
      }
      image.gray[static_cast<size_t>(y) * width + x] = static_cast<float>(std::round(value));
    }
  }
  const std::vector<Eigen::Vector2d> keypoints = DetectSiftKeypoints(image, 4000);
  ASSERT_GE(keypoints.size(), blobs.size());
  Eigen::Vector2d mean_offset = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& k : keypoints) {
    Eigen::Vector2d offset(1e9, 1e9);
    for (const Eigen::Vector3d& b : blobs) {
      if ((k - b.head<2>()).norm() < offset.norm()) offset = k - b.head<2>();
    }
    EXPECT_LT(offset.norm(), 0.15) << k.transpose();
    mean_offset += offset / keypoints.size();
  }
  EXPECT_LT(mean_offset.cwiseAbs().maxCoeff(), 0.05) << mean_offset.transpose();
}

Image FromRgb(int width, int height, const std::vector<uint8_t>& rgb) {
  Image image;
  image.width = width;
  image.height = height;
  image.rgb = rgb;
  image.gray.resize(static_cast<size_t>(width) * height);
  for (size_t i = 0; i < image.gray.size(); ++i) {
    image.gray[i] = static_cast<float>(0.299 * rgb[3 * i] + 0.587 * rgb[3 * i + 1] +
                                       0.114 * rgb[3 * i + 2]);
  }
  return image;
}

// A synthetic scene at the default image size, small in everything the test does not read.
SynthOptions SmallScene(int num_views, int sparse_points, int surface_points, int supersample) {
  SynthOptions synth;
  synth.num_views = num_views;
  synth.num_sparse_points = sparse_points;
  synth.gt_surface_points = surface_points;
  synth.supersample = supersample;
  return synth;
}

TEST(ReliablePixels, TempleSparseRingPairAgreesWithTheKnownCameras) {
  const std::string data = test::SharedDataDir();
  const std::string dir = data + "/middlebury_templeSparseRing";
  SDMVS_SKIP_IF_MISSING(data.empty() || !std::filesystem::exists(dir + "/sparse"), "no temple data");
  const Model model = ReadColmapModel(dir + "/sparse", dir + "/images");
  const int a = model.FindView("templeSR0001.png"), b = model.FindView("templeSR0002.png");
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  const Image ref = LoadImage(model.views[a].path);
  const Image src = LoadImage(model.views[b].path);
  const Camera& ref_cam = model.views[a].camera;
  const std::vector<Camera> src_cams = {model.views[b].camera};
  EmOptions options;
  const std::vector<ReliableMatch> matches =
      ReliableMatches(ref, ref_cam, {&src}, src_cams, options);
  const std::vector<Eigen::Vector2i> pixels = ReliablePixels(matches, ref.width, ref.height);
  EXPECT_EQ(pixels, ReliablePixels(ref, ref_cam, {&src}, src_cams, options));
  EXPECT_GT(pixels.size(), 50u);
  // The pixel centre (not the keypoint) against the matched source point: the pixel is what
  // the M-step evaluates.
  const Eigen::Matrix3d F = FundamentalMatrix(ref_cam, src_cams[0]);
  int close = 0;
  for (const ReliableMatch& m : matches) {
    const Eigen::Vector2d centre = m.x_ref.array().floor() + 0.5;
    close += EpipolarDistance(F, centre, m.x_src) < 2.0;
    EXPECT_LE(m.sampson_px, options.max_sampson_px);
  }
  EXPECT_GT(close, 0.9 * matches.size()) << close << " of " << matches.size();
  std::printf("temple 1-2: %zu matches, %zu pixels, %d with the pixel centre < 2 px off the line\n",
              matches.size(), pixels.size(), close);
  for (size_t i = 1; i < pixels.size(); ++i) {
    const bool ordered = pixels[i - 1].y() < pixels[i].y() ||
                         (pixels[i - 1].y() == pixels[i].y() && pixels[i - 1].x() < pixels[i].x());
    ASSERT_TRUE(ordered) << i;
  }
  // A tight threshold keeps fewer; mismatched inputs are errors.
  EmOptions tight = options;
  tight.max_sampson_px = 0.25f;
  EXPECT_LT(ReliableMatches(ref, ref_cam, {&src}, src_cams, tight).size(), matches.size());
  EXPECT_THROW(ReliablePixels(ref, ref_cam, {&src}, {}, options), Error);
  EXPECT_THROW(ReliablePixels(ref, ref_cam, {nullptr}, src_cams, options), Error);
  EXPECT_THROW(ReliablePixels(ref, ref_cam.Resized(320, 240), {&src}, src_cams, options), Error);
}

// A dark, low-contrast copy of a view (gray * 0.15 + 10, like the walnut's images) must give
// about as many keypoints as the original: SIFT's contrast threshold is absolute, so without
// the gray-range stretch the dark copy loses most of them (measured: 15 vs 152 on the walnut).
TEST(ReliablePixels, DarkImagesKeepTheirKeypoints) {
  const SynthOptions synth = SmallScene(2, 10, 100, 1);
  const SynthScene scene = RenderSyntheticScene(synth);
  const Image bright = FromRgb(synth.width, synth.height, scene.views[0].rgb);
  Image dark = bright;
  for (float& g : dark.gray) g = std::round(g * 0.15f + 10.0f);
  const size_t n_bright = DetectSiftKeypoints(bright, 4000).size();
  const size_t n_dark = DetectSiftKeypoints(dark, 4000).size();
  ASSERT_GT(n_bright, 100u);
  // 8-bit quantisation of the dark copy (39 gray levels) costs some keypoints; 0.6 leaves room
  // for that while failing the unstretched detector.
  EXPECT_GT(n_dark, n_bright * 6 / 10) << n_dark << " of " << n_bright;
}

TEST(ReliablePixels, SyntheticMatchesAgreeWithGroundTruthDepth) {
  const SynthOptions synth = SmallScene(5, 50, 1000, 2);
  const SynthScene scene = RenderSyntheticScene(synth);
  const SynthView& r = scene.views[2];
  const Image ref = FromRgb(synth.width, synth.height, r.rgb);
  std::vector<Image> images;
  std::vector<Camera> cams;
  for (int v : {1, 3}) {
    images.push_back(FromRgb(synth.width, synth.height, scene.views[v].rgb));
    cams.push_back(scene.views[v].camera);
  }
  const std::vector<const Image*> srcs = {&images[0], &images[1]};
  const std::vector<ReliableMatch> matches = ReliableMatches(ref, r.camera, srcs, cams, EmOptions());
  const std::vector<Eigen::Vector2i> pixels = ReliablePixels(matches, ref.width, ref.height);
  EXPECT_GT(pixels.size(), 50u);
  int close = 0;
  std::vector<double> errors;
  for (const ReliableMatch& m : matches) {
    const int x = static_cast<int>(std::floor(m.x_ref.x()));
    const int y = static_cast<int>(std::floor(m.x_ref.y()));
    const double depth = r.depth.At(x, y);
    ASSERT_GT(depth, 0);
    const Eigen::Vector3d X = r.camera.Unproject(m.x_ref, depth);
    const double error = (cams[m.source].Project(X) - m.x_src).norm();
    errors.push_back(error);
    close += error < 2.0;
  }
  EXPECT_GT(close, 0.9 * matches.size()) << close << " of " << matches.size();
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  std::printf("synthetic: %zu matches, %zu pixels, median GT reprojection error %.3f px\n",
              matches.size(), pixels.size(), errors[errors.size() / 2]);
}

// The depth stage detects SIFT once per image and matches those features against every
// reference that lists the image as a source: that must give what matching the images does.
TEST(ReliablePixels, FeaturesDetectedOnceMatchLikeTheImages) {
  const SynthOptions synth = SmallScene(4, 50, 1000, 2);
  const SynthScene scene = RenderSyntheticScene(synth);
  std::vector<Image> images;
  std::vector<SiftFeatures> features;
  for (const SynthView& v : scene.views) {
    images.push_back(FromRgb(synth.width, synth.height, v.rgb));
    features.push_back(DetectSiftFeatures(images.back(), EmOptions().max_features));
    EXPECT_EQ(features.back().descriptor_size, 128);
    EXPECT_EQ(features.back().descriptors.size(), features.back().points.size() * 128);
    EXPECT_EQ(features.back().points, DetectSiftKeypoints(images.back(), EmOptions().max_features));
  }
  size_t total = 0;
  for (size_t ref = 0; ref < scene.views.size(); ++ref) {
    std::vector<const Image*> src_images;
    std::vector<const SiftFeatures*> src_features;
    std::vector<Camera> cams;
    for (size_t s = 0; s < scene.views.size(); ++s) {
      if (s == ref) continue;
      src_images.push_back(&images[s]);
      src_features.push_back(&features[s]);
      cams.push_back(scene.views[s].camera);
    }
    const Camera& cam = scene.views[ref].camera;
    const std::vector<ReliableMatch> from_images = ReliableMatches(images[ref], cam, src_images, cams, EmOptions());
    const std::vector<ReliableMatch> from_features =
        ReliableMatches(features[ref], cam, src_features, cams, EmOptions());
    ASSERT_EQ(from_features.size(), from_images.size()) << "reference " << ref;
    for (size_t i = 0; i < from_images.size(); ++i) {
      EXPECT_EQ(from_features[i].x_ref, from_images[i].x_ref);
      EXPECT_EQ(from_features[i].x_src, from_images[i].x_src);
      EXPECT_EQ(from_features[i].source, from_images[i].source);
      EXPECT_EQ(from_features[i].sampson_px, from_images[i].sampson_px);
    }
    total += from_images.size();
    EXPECT_THROW(ReliableMatches(features[ref], cam.Resized(synth.width / 2, synth.height / 2), src_features,
                                 cams, EmOptions()),
                 Error);
    EXPECT_THROW(ReliableMatches(features[ref], cam, src_features, {}, EmOptions()), Error);
  }
  EXPECT_GT(total, 100u);
}

}  // namespace
}  // namespace sdmvs
