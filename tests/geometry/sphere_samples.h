// Test helpers: uniform samples on a sphere and uniform noise in its bounding box.
#pragma once
#include <Eigen/Core>

#include <cmath>
#include <random>
#include <vector>

namespace sdmvs::test {

// n points uniform on the sphere (centre, radius); *normals (outward) when not null.
inline std::vector<Eigen::Vector3f> SampleSphere(size_t n, const Eigen::Vector3f& centre, float radius,
                                                 uint64_t seed, std::vector<Eigen::Vector3f>* normals) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  std::vector<Eigen::Vector3f> points;
  if (normals != nullptr) normals->clear();
  while (points.size() < n) {
    Eigen::Vector3f d(gauss(rng), gauss(rng), gauss(rng));
    const float length = d.norm();
    if (length < 1e-6f) continue;
    d /= length;  // a normalised Gaussian vector is uniform on the sphere
    points.push_back(centre + radius * d);
    if (normals != nullptr) normals->push_back(d);
  }
  return points;
}

// n points uniform in the sphere's bounding cube, at least `margin` off the surface (a point
// within the inliers' own sampling band cannot be told from an inlier by any local test).
inline std::vector<Eigen::Vector3f> SampleBoxNoise(size_t n, const Eigen::Vector3f& centre, float radius,
                                                   float margin, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> uniform(-radius, radius);
  std::vector<Eigen::Vector3f> points;
  while (points.size() < n) {
    const Eigen::Vector3f offset(uniform(rng), uniform(rng), uniform(rng));
    if (std::abs(offset.norm() - radius) < margin) continue;
    points.push_back(centre + offset);
  }
  return points;
}

}  // namespace sdmvs::test
