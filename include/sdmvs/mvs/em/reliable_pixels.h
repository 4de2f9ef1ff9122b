// Reliable pixels for the EM M-step (DESIGN §3.8): reference pixels where a SIFT feature is
// matched to some source (OpenCV SIFT, brute-force L2, Lowe ratio test) and the match agrees
// with the KNOWN cameras (Sampson distance under their fundamental matrix <= max_sampson_px).
//
// Coordinates are COLMAP's continuous ones (camera.h: pixel (u, v) covers [u, u+1) x [v, v+1),
// centre (u + 0.5, v + 0.5)). OpenCV puts pixel centres on integers, and OpenCV 4.6's SIFT
// reports its keypoints a further 0.25 px off (its 2x upsampled first octave), so a keypoint
// at pt is at pt + (0.25, 0.25) here (checked on rendered blobs in tests/em).
#pragma once
#include <Eigen/Core>
#include <vector>

#include "sdmvs/core/camera.h"
#include "sdmvs/core/image.h"
#include "sdmvs/mvs/em/em_weights.h"

namespace sdmvs {

// The OpenCV SIFT keypoints of one image (8-bit from Image::gray) and their descriptors. An
// image is a source of several references: the depth stage detects once per image and
// matches the same features against each of them.
struct SiftFeatures {
  int width = 0, height = 0;            // the image's size, pixels
  std::vector<Eigen::Vector2d> points;  // continuous coordinates, one per keypoint
  int descriptor_size = 0;              // floats per descriptor (128)
  std::vector<float> descriptors;       // points.size() x descriptor_size, row-major
};

// At most max_features keypoints (strongest first), one entry per keypoint orientation, so
// positions can repeat. Throws Error for an image whose gray values do not match its size.
SiftFeatures DetectSiftFeatures(const Image& image, int max_features);

// DetectSiftFeatures(image, max_features).points.
std::vector<Eigen::Vector2d> DetectSiftKeypoints(const Image& image, int max_features);

// F with x_src^T F x_ref = 0 for corresponding continuous homogeneous coordinates:
// F = K_s^-T [t]x R K_r^-1, (R, t) the pose of src relative to ref (X_s = R X_r + t).
Eigen::Matrix3d FundamentalMatrix(const Camera& ref, const Camera& src);

// First-order geometric (Sampson) distance of the pair, pixels: the square root of
// (x_s^T F x_r)^2 / ((F x_r)_0^2 + (F x_r)_1^2 + (F^T x_s)_0^2 + (F^T x_s)_1^2). It spreads the
// error over both images: a source point moved d off its epipolar line by itself scores about
// d / sqrt(2) between similar cameras.
double SampsonDistance(const Eigen::Matrix3d& F, const Eigen::Vector2d& x_ref,
                       const Eigen::Vector2d& x_src);

// Distance of x_src to the epipolar line F x_ref in the source image, pixels.
double EpipolarDistance(const Eigen::Matrix3d& F, const Eigen::Vector2d& x_ref,
                        const Eigen::Vector2d& x_src);

// One SIFT match that passed the ratio test and the Sampson test.
struct ReliableMatch {
  Eigen::Vector2d x_ref;   // continuous reference coordinates of the keypoint
  Eigen::Vector2d x_src;   // continuous source coordinates of its match
  int source = -1;         // index into the sources given
  double sampson_px = 0;   // SampsonDistance of the pair
};

// Every reliable match of ref against each source, sources in order. Throws Error when the
// source and camera lists differ in length, an image pointer is null, or an image's size
// differs from its camera's.
std::vector<ReliableMatch> ReliableMatches(const Image& ref, const Camera& ref_cam,
                                           const std::vector<const Image*>& sources,
                                           const std::vector<Camera>& src_cams,
                                           const EmOptions& options);
// The same from features already detected (with options.max_features).
std::vector<ReliableMatch> ReliableMatches(const SiftFeatures& ref, const Camera& ref_cam,
                                           const std::vector<const SiftFeatures*>& sources,
                                           const std::vector<Camera>& src_cams,
                                           const EmOptions& options);

// The reference pixels (floor of the continuous keypoint position, inside the image) with a
// reliable match in at least one source, deduplicated and sorted by (y, x).
std::vector<Eigen::Vector2i> ReliablePixels(const Image& ref, const Camera& ref_cam,
                                            const std::vector<const Image*>& sources,
                                            const std::vector<Camera>& src_cams,
                                            const EmOptions& options);
// The same from matches already computed.
std::vector<Eigen::Vector2i> ReliablePixels(const std::vector<ReliableMatch>& matches, int width,
                                            int height);

}  // namespace sdmvs
