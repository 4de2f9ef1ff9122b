#include "mvs/reference/geometry_reference.h"

#include <algorithm>
#include <cmath>

#include "mvs/reference/math_reference.h"

namespace sdmvs::reference {

float Dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

Vec3 Normalize(const Vec3& v) {
  const float inv = 1.0f / std::sqrt(Dot(v, v));
  return {v.x * inv, v.y * inv, v.z * inv};
}

Vec3 PixelRay(const Intrinsics& K, float u, float v) {
  return {(u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0f};
}

float DepthFromPlane(const Intrinsics& K, const Vec4& plane, float u, float v) {
  const Vec3 ray = PixelRay(K, u, v);
  const float denom = plane.x * ray.x + plane.y * ray.y + plane.z * ray.z;
  return -plane.w / denom;
}

float PlaneDistance(const Intrinsics& K, const Vec3& n, float u, float v, float depth) {
  const Vec3 r = PixelRay(K, u, v);
  const Vec3 X{r.x * depth, r.y * depth, r.z * depth};
  return -(n.x * X.x + n.y * X.y + n.z * X.z);
}

Mat3 PlaneHomography(const float* sp, const Vec4& plane) {
  const float inv_d = 1.0f / plane.w;
  const float m0 = plane.x * sp[12] * inv_d;
  const float m1 = plane.y * sp[13] * inv_d;
  const float m2 = (plane.x * sp[14] + plane.y * sp[15] + plane.z) * inv_d;
  Mat3 h;
  for (int r = 0; r < 3; ++r) {
    const float k = sp[9 + r];
    h[3 * r + 0] = sp[3 * r + 0] - k * m0;
    h[3 * r + 1] = sp[3 * r + 1] - k * m1;
    h[3 * r + 2] = sp[3 * r + 2] - k * m2;
  }
  return h;
}

Vec3 ApplyHomography(const Mat3& h, float u, float v) {
  const float w = h[6] * u + h[7] * v + h[8];
  const float iw = 1.0f / w;
  return {(h[0] * u + h[1] * v + h[2]) * iw, (h[3] * u + h[4] * v + h[5]) * iw, w};
}

namespace {

// The four texels and weights of a bilinear sample (common.cl BilinearCorners).
struct BilinearCorners {
  int x0, y0, x1, y1;
  float ax, ay;
};

BilinearCorners BilinearCornersAt(int width, int height, float u, float v) {
  BilinearCorners c;
  const float px = std::clamp(u - 0.5f, 0.0f, static_cast<float>(width - 1));
  const float py = std::clamp(v - 0.5f, 0.0f, static_cast<float>(height - 1));
  c.x0 = std::min(static_cast<int>(px), width - 1);
  c.y0 = std::min(static_cast<int>(py), height - 1);
  c.x1 = std::min(c.x0 + 1, width - 1);
  c.y1 = std::min(c.y0 + 1, height - 1);
  c.ax = px - static_cast<float>(c.x0);
  c.ay = py - static_cast<float>(c.y0);
  return c;
}

float BilinearBlend(const BilinearCorners& k, float a, float b, float c, float d) {
  const float top = a * (1.0f - k.ax) + b * k.ax;
  const float bottom = c * (1.0f - k.ax) + d * k.ax;
  return top * (1.0f - k.ay) + bottom * k.ay;
}

}  // namespace

float SampleBilinear(const float* image, int width, int height, float u, float v) {
  const BilinearCorners k = BilinearCornersAt(width, height, u, v);
  return BilinearBlend(k, image[k.y0 * width + k.x0], image[k.y0 * width + k.x1],
                       image[k.y1 * width + k.x0], image[k.y1 * width + k.x1]);
}

float LaplacianAt(const float* image, int width, int height, int x, int y) {
  const int xm = std::max(x - 1, 0), xp = std::min(x + 1, width - 1);
  const int ym = std::max(y - 1, 0), yp = std::min(y + 1, height - 1);
  return image[ym * width + x] + image[yp * width + x] + image[y * width + xm] +
         image[y * width + xp] - 4.0f * image[y * width + x];
}

float SampleLaplacianBilinear(const float* image, int width, int height, float u, float v) {
  const BilinearCorners k = BilinearCornersAt(width, height, u, v);
  return BilinearBlend(k, LaplacianAt(image, width, height, k.x0, k.y0),
                       LaplacianAt(image, width, height, k.x1, k.y0),
                       LaplacianAt(image, width, height, k.x0, k.y1),
                       LaplacianAt(image, width, height, k.x1, k.y1));
}

Vec3 RandomNormal(RandomStream* rng, const Vec3& ray) {
  float q1, q2, s;
  int tries = 0;
  do {
    q1 = 2.0f * rng->NextUniform() - 1.0f;
    q2 = 2.0f * rng->NextUniform() - 1.0f;
    s = q1 * q1 + q2 * q2;
    ++tries;
  } while (s >= 1.0f && tries < 64);
  if (s >= 1.0f) {
    q1 = 0.0f;
    q2 = 0.0f;
    s = 0.0f;
  }
  const float root = std::sqrt(1.0f - s);
  Vec3 n{2.0f * q1 * root, 2.0f * q2 * root, 1.0f - 2.0f * s};
  if (Dot(n, ray) > 0.0f) n = {-n.x, -n.y, -n.z};
  return Normalize(n);
}

Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

Vec3 RotateRodrigues(const Vec3& v, const Vec3& k, float theta) {
  const SinCos sc = PortableSinCos(theta);
  const float c = sc.cos, s = sc.sin;
  const Vec3 kv = Cross(k, v);
  const float kd = Dot(k, v) * (1.0f - c);
  return {v.x * c + kv.x * s + k.x * kd, v.y * c + kv.y * s + k.y * kd, v.z * c + kv.z * s + k.z * kd};
}

Vec3 PerturbNormal(RandomStream* rng, const Vec3& n, const Vec3& ray, float max_angle) {
  const float a1 = (rng->NextUniform() - 0.5f) * max_angle;
  const float a2 = (rng->NextUniform() - 0.5f) * max_angle;
  const float a3 = (rng->NextUniform() - 0.5f) * max_angle;
  const SinCos sc1 = PortableSinCos(a1), sc2 = PortableSinCos(a2), sc3 = PortableSinCos(a3);
  const float s1 = sc1.sin, c1 = sc1.cos;
  const float s2 = sc2.sin, c2 = sc2.cos;
  const float s3 = sc3.sin, c3 = sc3.cos;
  const float r00 = c2 * c3, r01 = -c2 * s3, r02 = s2;
  const float r10 = c1 * s3 + c3 * s1 * s2, r11 = c1 * c3 - s1 * s2 * s3, r12 = -c2 * s1;
  const float r20 = s1 * s3 - c1 * c3 * s2, r21 = c3 * s1 + c1 * s2 * s3, r22 = c1 * c2;
  Vec3 p{r00 * n.x + r01 * n.y + r02 * n.z, r10 * n.x + r11 * n.y + r12 * n.z,
         r20 * n.x + r21 * n.y + r22 * n.z};
  if (Dot(p, ray) >= 0.0f) p = n;
  return Normalize(p);
}

}  // namespace sdmvs::reference
