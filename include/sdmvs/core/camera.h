// Camera: pinhole intrinsics and a world-to-camera pose, in COLMAP's conventions.
// Pixel (u, v) of an image has its centre at continuous coordinate (u + 0.5, v + 0.5); K maps
// camera-frame rays to continuous coordinates. x_cam = R * X_world + t, centre C = -R^T t.
#pragma once
#include <Eigen/Core>
#include <string>

namespace sdmvs {

struct Camera {
  int width = 0;                                       // image width, pixels
  int height = 0;                                      // image height, pixels
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();     // intrinsics, pixels
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();     // world -> camera rotation
  Eigen::Vector3d t = Eigen::Vector3d::Zero();         // world -> camera translation, scene units

  double fx() const { return K(0, 0); }
  double fy() const { return K(1, 1); }
  double cx() const { return K(0, 2); }
  double cy() const { return K(1, 2); }

  // Camera centre in world coordinates.
  Eigen::Vector3d Center() const { return -R.transpose() * t; }
  // World point -> camera frame.
  Eigen::Vector3d ToCamera(const Eigen::Vector3d& X) const { return R * X + t; }
  // Camera frame -> continuous image coordinates (no visibility test).
  Eigen::Vector2d ProjectCamera(const Eigen::Vector3d& Xc) const;
  // World point -> continuous image coordinates; depth (camera z) via *depth when given.
  Eigen::Vector2d Project(const Eigen::Vector3d& X, double* depth = nullptr) const;
  // Continuous image coordinates and camera-z depth -> world point.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& uv, double depth) const;

  // The same camera for the image resized to new_width x new_height (K scaled per axis).
  Camera Resized(int new_width, int new_height) const;

  // Throws Error naming `what` (e.g. "camera 3 in sparse/cameras.txt") when the focal
  // length is not finite and positive, the size is not positive, or R is not a rotation.
  void Check(const std::string& what) const;
};

}  // namespace sdmvs
