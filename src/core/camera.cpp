#include "sdmvs/core/camera.h"

#include <Eigen/Dense>
#include <cmath>
#include <sstream>

#include "sdmvs/core/error.h"

namespace sdmvs {

Eigen::Vector2d Camera::ProjectCamera(const Eigen::Vector3d& Xc) const {
  const Eigen::Vector3d p = K * Xc;
  return p.head<2>() / p.z();
}

Eigen::Vector2d Camera::Project(const Eigen::Vector3d& X, double* depth) const {
  const Eigen::Vector3d Xc = ToCamera(X);
  if (depth) *depth = Xc.z();
  return ProjectCamera(Xc);
}

Eigen::Vector3d Camera::Unproject(const Eigen::Vector2d& uv, double depth) const {
  // K is upper triangular with K(2,2) = 1, so K^-1 (u, v, 1) has z = 1 and scaling by the
  // camera-z depth gives the camera-frame point directly.
  const Eigen::Vector3d ray = K.triangularView<Eigen::Upper>().solve(Eigen::Vector3d(uv.x(), uv.y(), 1.0));
  const Eigen::Vector3d Xc = ray * (depth / ray.z());
  return R.transpose() * (Xc - t);
}

Camera Camera::Resized(int new_width, int new_height) const {
  Require(width > 0 && height > 0 && new_width > 0 && new_height > 0,
          "Camera::Resized: sizes must be positive (from " + std::to_string(width) + "x" +
              std::to_string(height) + " to " + std::to_string(new_width) + "x" +
              std::to_string(new_height) + ")");
  // Continuous coordinates with pixel centres at +0.5 scale exactly by the size ratio, so the
  // whole first / second row of K scales (focal, skew and principal point alike).
  const double sx = static_cast<double>(new_width) / width;
  const double sy = static_cast<double>(new_height) / height;
  Camera out = *this;
  out.width = new_width;
  out.height = new_height;
  out.K.row(0) *= sx;
  out.K.row(1) *= sy;
  return out;
}

void Camera::Check(const std::string& what) const {
  auto fail = [&](const std::string& why) { throw Error(what + ": " + why); };
  if (width <= 0 || height <= 0) {
    fail("image size " + std::to_string(width) + "x" + std::to_string(height) + " is not positive");
  }
  auto finite_positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!finite_positive(fx()) || !finite_positive(fy())) {
    std::ostringstream s;
    s << "focal length fx = " << fx() << ", fy = " << fy() << " must be finite and positive";
    fail(s.str());
  }
  if (!K.allFinite() || K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1) {
    fail("intrinsic matrix K must be finite and upper triangular with K(2,2) = 1");
  }
  if (!R.allFinite() || !t.allFinite()) fail("pose contains a non-finite value");
  const double orthonormality = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  if (orthonormality > 1e-6 || std::abs(det - 1.0) > 1e-6) {
    std::ostringstream s;
    s << "R is not a rotation (max |R^T R - I| = " << orthonormality << ", det = " << det << ")";
    fail(s.str());
  }
}

}  // namespace sdmvs
