// Scalar C++ twins of the geometry blocks in kernels/common.cl: rays, plane <-> depth,
// plane-induced homography, bilinear sampling, random and perturbed normals. Same float
// arithmetic in the same order as the kernels, so results agree to a few ulps.
#pragma once
#include <array>

#include "mvs/reference/rng_reference.h"

namespace sdmvs::reference {

struct Vec3 {
  float x = 0, y = 0, z = 0;
};
struct Vec4 {
  float x = 0, y = 0, z = 0, w = 0;  // plane: normal (x, y, z), distance w = -n.X
};
// Intrinsics fx, fy, cx, cy.
struct Intrinsics {
  float fx = 1, fy = 1, cx = 0, cy = 0;
};
using Mat3 = std::array<float, 9>;  // row-major

float Dot(const Vec3& a, const Vec3& b);
Vec3 Normalize(const Vec3& v);

Vec3 PixelRay(const Intrinsics& K, float u, float v);
float DepthFromPlane(const Intrinsics& K, const Vec4& plane, float u, float v);
float PlaneDistance(const Intrinsics& K, const Vec3& normal, float u, float v, float depth);
// `source_params` is the 16-float block of src/mvs/source_params.h.
Mat3 PlaneHomography(const float* source_params, const Vec4& plane);
Vec3 ApplyHomography(const Mat3& h, float u, float v);
float SampleBilinear(const float* image, int width, int height, float u, float v);
// The 4-neighbour Laplacian at pixel (x, y), neighbours clamped into the image (common.cl).
float LaplacianAt(const float* image, int width, int height, int x, int y);
// SampleBilinear of the image's Laplacian: LaplacianAt at the four corners, blended.
float SampleLaplacianBilinear(const float* image, int width, int height, float u, float v);
Vec3 RandomNormal(RandomStream* rng, const Vec3& ray);
// Rodrigues' rotation of v about the unit axis k by theta (full formula, norm-preserving).
Vec3 RotateRodrigues(const Vec3& v, const Vec3& k, float theta);
Vec3 Cross(const Vec3& a, const Vec3& b);

Vec3 PerturbNormal(RandomStream* rng, const Vec3& n, const Vec3& ray, float max_angle);

}  // namespace sdmvs::reference
