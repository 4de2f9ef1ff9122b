#include "mvs/reference/refine_reference.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "mvs/reference/math_reference.h"
#include "sdmvs/core/error.h"

namespace sdmvs::reference {

namespace {

constexpr float kPi = 3.14159274101257324219f;  // M_PI_F

Vec4 PlaneAt(const float* planes, int index) {
  const float* p = planes + 4 * static_cast<size_t>(index);
  return {p[0], p[1], p[2], p[3]};
}

}  // namespace

Refinement RefinementFromName(const std::string& name) {
  if (name == "none") return Refinement::kNone;
  if (name == "gipuma") return Refinement::kGipuma;
  if (name == "acmmp") return Refinement::kAcmmp;
  if (name == "spherical") return Refinement::kSpherical;
  throw Error("--PatchMatch.refine '" + name + "': allowed values are none, gipuma, acmmp, spherical");
}

Vec3 RandomPerpendicular(RandomStream* rng, const Vec3& n) {
  const float phi = 2.0f * kPi * rng->NextUniform();
  const Vec3 helper = std::fabs(n.x) < 0.9f ? Vec3{1.0f, 0.0f, 0.0f} : Vec3{0.0f, 1.0f, 0.0f};
  const Vec3 a = Normalize(Cross(n, helper));
  const Vec3 b = Cross(n, a);
  const SinCos sc = PortableSinCos(phi);
  const float c = sc.cos, s = sc.sin;
  return {a.x * c + b.x * s, a.y * c + b.y * s, a.z * c + b.z * s};
}

void TryCandidate(const ProblemView& pb, const RefPatch& patch, int x, int y, const Vec3& n,
                  float depth, Vec4* plane, float* cost, const float* weights, float weight_sum,
                  uint32_t* evals, bool* accepted) {
  const float u = static_cast<float>(x) + 0.5f, v = static_cast<float>(y) + 0.5f;
  if (!(Dot(n, PixelRay(pb.K, u, v)) < 0.0f)) return;  // faces away from the camera
  const Vec4 candidate{n.x, n.y, n.z, PlaneDistance(pb.K, n, u, v, depth)};
  const float d = DepthFromPlane(pb.K, candidate, u, v);
  if (!DepthInRange(pb, d)) return;
  const float c = WeightedCostBelow(pb, patch, x, y, candidate, weights, weight_sum, *cost, evals);
  if (c < *cost) {
    *plane = candidate;
    *cost = c;
    *accepted = true;
  }
}

void RefineAcmmp(const ProblemView& pb, const RefPatch& patch, int x, int y, Vec4* plane, float* cost,
                 const float* weights, float weight_sum, RandomStream* rng, uint32_t* evals) {
  const float u = static_cast<float>(x) + 0.5f, v = static_cast<float>(y) + 0.5f;
  const Vec3 ray = PixelRay(pb.K, u, v);
  const Vec3 n{plane->x, plane->y, plane->z};
  const float depth = DepthFromPlane(pb.K, *plane, u, v);
  const float depth_rand = pb.depth_min + rng->NextUniform() * (pb.depth_max - pb.depth_min);
  const Vec3 n_rand = RandomNormal(rng, ray);
  const float lo = std::fmax((1.0f - kRefineDepthPerturbation) * depth, pb.depth_min);
  const float hi = std::fmin((1.0f + kRefineDepthPerturbation) * depth, pb.depth_max);
  const float depth_pert = lo < hi ? lo + rng->NextUniform() * (hi - lo) : depth;
  const Vec3 n_pert = PerturbNormal(rng, n, ray, kRefineDepthPerturbation * kPi);

  const float depths[5] = {depth_rand, depth, depth_rand, depth, depth_pert};
  const Vec3 normals[5] = {n, n_rand, n_rand, n_pert, n};
  bool accepted = false;
  for (int i = 0; i < 5; ++i) {
    TryCandidate(pb, patch, x, y, normals[i], depths[i], plane, cost, weights, weight_sum, evals, &accepted);
  }
}

void RefineGipuma(const ProblemView& pb, const RefPatch& patch, int x, int y, Vec4* plane, float* cost,
                  const float* weights, float weight_sum, RandomStream* rng, uint32_t* evals) {
  const float u = static_cast<float>(x) + 0.5f, v = static_cast<float>(y) + 0.5f;
  const Vec3 ray = PixelRay(pb.K, u, v);
  float half_range = 0.5f * (pb.depth_max - pb.depth_min);
  float angle = 0.5f * kPi;
  for (int round = 0; round < kGipumaRounds; ++round) {
    const Vec3 n{plane->x, plane->y, plane->z};
    const float depth = DepthFromPlane(pb.K, *plane, u, v);
    const float d = std::min(std::max(depth + (2.0f * rng->NextUniform() - 1.0f) * half_range, pb.depth_min),
                             pb.depth_max);
    const Vec3 np = PerturbNormal(rng, n, ray, 2.0f * angle);
    bool accepted = false;
    TryCandidate(pb, patch, x, y, np, d, plane, cost, weights, weight_sum, evals, &accepted);
    half_range *= 0.5f;
    angle *= 0.5f;
  }
}

Vec3 SphericalMove(const Vec3& n, const Vec3& e1, const Vec3& e2, float theta1, float theta2) {
  return Normalize(RotateRodrigues(RotateRodrigues(n, e1, theta1), e2, theta2));
}

bool NextDirections(const Vec3& n, const Vec3& n2, Vec3* e1, Vec3* e2) {
  const Vec3 move{n2.x - n.x, n2.y - n.y, n2.z - n.z};
  const float len = std::sqrt(Dot(move, move));
  if (!(len > 1e-6f)) return false;
  *e1 = {move.x / len, move.y / len, move.z / len};
  *e2 = Normalize(Cross(n2, *e1));
  return true;
}

void PatchDepthInterval(const ProblemView& pb, const RefPatch& patch, const float* planes, int x,
                        int y, int level, float depth, float* lo_out, float* hi_out) {
  float lo = depth, hi = depth;
  const float scale = static_cast<float>(1 << level);
  std::vector<float> level_ox, level_oy, dist;
  const std::vector<float>* ox = &patch[0].ox;
  const std::vector<float>* oy = &patch[0].oy;
  if (level > 0) {
    std::array<uint8_t, 4> b{0, 0, 0, 0};
    if (pb.window.deformed) {
      const int lw = std::max(1, pb.width >> level), lh = std::max(1, pb.height >> level);
      const int lx = std::min(x >> level, lw - 1), ly = std::min(y >> level, lh - 1);
      b = pb.boundaries.at(level)[static_cast<size_t>(ly) * lw + lx];
    }
    WindowLayout(b, pb.window, &level_ox, &level_oy, &dist);
    ox = &level_ox;
    oy = &level_oy;
  }
  for (size_t k = 0; k < ox->size(); ++k) {
    int xx = x + static_cast<int>(std::rint((*ox)[k] * scale));
    const int yy = y + static_cast<int>(std::rint((*oy)[k] * scale));
    if (((xx + yy) & 1) == ((x + y) & 1)) xx += xx + 1 < pb.width ? 1 : -1;
    if (xx < 0 || xx >= pb.width || yy < 0 || yy >= pb.height) continue;
    const float d = DepthFromPlane(pb.K, PlaneAt(planes, yy * pb.width + xx), static_cast<float>(xx) + 0.5f,
                                   static_cast<float>(yy) + 0.5f);
    if (!DepthInRange(pb, d)) continue;
    lo = std::fmin(lo, d);
    hi = std::fmax(hi, d);
  }
  *lo_out = lo;
  *hi_out = hi;
}

void RefineSpherical(const ProblemView& pb, const RefPatch& patch, const float* planes, int x, int y,
                     Vec4* plane, float* cost, const float* weights, float weight_sum,
                     RandomStream* rng, uint32_t* evals) {
  const float u = static_cast<float>(x) + 0.5f, v = static_cast<float>(y) + 0.5f;
  Vec3 e1{0.0f, 0.0f, 0.0f}, e2 = e1;
  bool follow = false;  // the previous round was accepted: descend along its move
  for (int round = 1; round <= kSphericalRounds; ++round) {
    const Vec3 n{plane->x, plane->y, plane->z};
    const float depth = DepthFromPlane(pb.K, *plane, u, v);
    if (!follow) {
      e1 = RandomPerpendicular(rng, n);
      e2 = Cross(n, e1);
    }
    const float max_angle = (5.0f * kPi / 180.0f) * static_cast<float>(1 << (kSphericalRounds - round));
    const float theta1 = rng->NextUniform() * max_angle;
    const float theta2 = rng->NextUniform() * max_angle;
    const Vec3 n2 = SphericalMove(n, e1, e2, theta1, theta2);
    float lo, hi;
    PatchDepthInterval(pb, patch, planes, x, y, kSphericalRounds - round, depth, &lo, &hi);
    const float d = lo + rng->NextUniform() * (hi - lo);
    bool accepted = false, normal_moved = false;
    TryCandidate(pb, patch, x, y, n, d, plane, cost, weights, weight_sum, evals, &accepted);
    bool step = false;
    TryCandidate(pb, patch, x, y, n2, depth, plane, cost, weights, weight_sum, evals, &step);
    normal_moved |= step;
    step = false;
    TryCandidate(pb, patch, x, y, n2, d, plane, cost, weights, weight_sum, evals, &step);
    normal_moved |= step;
    follow = normal_moved && NextDirections(n, n2, &e1, &e2);
  }
}

}  // namespace sdmvs::reference
