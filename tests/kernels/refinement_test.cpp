// Spherical gradient refinement (DESIGN §3.7), checked against the paper's intent rather than
// only kernel = twin:
//  * a spherical move keeps |n| = 1 and never turns n by more than theta1 + theta2;
//  * after an accepted move, the next round's moves continue along it (positive mean cosine
//    between the next move and the last one over many draws of the round's angles): the
//    descent the paper describes;
//  * the pixelwise depth interval of round i reads the deformed patch of level N_max - i, shaped
//    by that level's boundary distances, not the level-0 patch scaled up;
//  * the kernel's SphericalMove / NextDirections (refine.cl) compute the twin's values.
// The helpers tested are the ones RefineSpherical (kernel and twin) calls.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "cl/context.h"
#include "mvs/depth/patch_match_programs.h"
#include "mvs/depth/problem_packing.h"
#include "mvs/reference/geometry_reference.h"
#include "mvs/reference/problem_reference.h"
#include "mvs/reference/refine_reference.h"
#include "sdmvs/mvs/depth/full_method.h"
#include "test_support.h"

namespace sdmvs {
namespace {

using reference::Vec3;

constexpr float kPi = 3.14159265f;

Vec3 RandomUnit(std::mt19937& rng) {
  std::normal_distribution<float> g;
  return reference::Normalize({g(rng), g(rng), g(rng)});
}

Vec3 Minus(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }

// The largest rotation angle of round `round` (1-based): 5 deg 2^(N_max - round).
float MaxAngle(int round) {
  return (5.0f * kPi / 180.0f) * static_cast<float>(1 << (kSphericalRounds - round));
}

TEST(SphericalRefinement, MoveKeepsTheNormAndBoundsTheAngle) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> angle(0.0f, MaxAngle(1));
  for (int t = 0; t < 10000; ++t) {
    const Vec3 n = RandomUnit(rng);
    const Vec3 axis = RandomUnit(rng);  // not perpendicular to n: the full formula is needed
    const Vec3 r = reference::RotateRodrigues(n, axis, angle(rng));
    ASSERT_NEAR(std::sqrt(reference::Dot(r, r)), 1.0f, 1e-6f);
    // Axes perpendicular to n, as the first round draws them.
    const Vec3 e1 = reference::Normalize(reference::Cross(n, RandomUnit(rng)));
    const Vec3 e2 = reference::Cross(n, e1);
    const float t1 = angle(rng), t2 = angle(rng);
    const Vec3 n2 = reference::SphericalMove(n, e1, e2, t1, t2);
    ASSERT_NEAR(std::sqrt(reference::Dot(n2, n2)), 1.0f, 1e-6f);
    const float turned = std::acos(std::clamp(reference::Dot(n, n2), -1.0f, 1.0f));
    ASSERT_LE(turned, t1 + t2 + 1e-4f);
  }
}

// The statistics of "the next move after an accepted one": mean cosine between the move of
// round `round` + 1 and the accepted move of round `round`, and the share of draws whose next
// move goes forward (cosine > 0).
struct FollowStats {
  double mean_cosine = 0;
  double forward_share = 0;
};

FollowStats NextMoveAgainstLastMove(int round, int draws, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> angle(0.0f, MaxAngle(round));
  std::uniform_real_distribution<float> next_angle(0.0f, MaxAngle(round + 1));
  double sum = 0;
  int forward = 0, counted = 0;
  for (int t = 0; t < draws; ++t) {
    const Vec3 n = RandomUnit(rng);
    const Vec3 e1 = reference::Normalize(reference::Cross(n, RandomUnit(rng)));
    const Vec3 e2 = reference::Cross(n, e1);
    const Vec3 n2 = reference::SphericalMove(n, e1, e2, angle(rng), angle(rng));
    Vec3 f1, f2;
    if (!reference::NextDirections(n, n2, &f1, &f2)) continue;
    const Vec3 n3 = reference::SphericalMove(n2, f1, f2, next_angle(rng), next_angle(rng));
    const Vec3 last = reference::Normalize(Minus(n2, n)), next = reference::Normalize(Minus(n3, n2));
    const double c = reference::Dot(last, next);
    sum += c;
    forward += c > 0;
    ++counted;
  }
  return {sum / std::max(counted, 1), static_cast<double>(forward) / std::max(counted, 1)};
}

TEST(SphericalRefinement, TheNextMoveContinuesAlongTheAcceptedOne) {
  for (int round = 1; round < kSphericalRounds; ++round) {
    const FollowStats s = NextMoveAgainstLastMove(round, 20000, 7 + round);
    // Both angles are drawn from [0, max]: the rotation about e2 (= n'' x e1) carries the
    // normal forward along e1 by theta2, the one about e1 sideways by theta1, so the expected
    // cosine is E[t2 / sqrt(t1^2 + t2^2)] ~ 0.63 for equal ranges. A reversed e2 gives -0.63;
    // a random direction gives 0. The bounds leave room for the sampling error (~0.005).
    std::printf("round %d -> %d: mean cosine %.3f, forward %.1f %%\n", round, round + 1,
                s.mean_cosine, 100.0 * s.forward_share);
    EXPECT_GT(s.mean_cosine, 0.5) << "round " << round;
    EXPECT_GT(s.forward_share, 0.9) << "round " << round;
  }
}

TEST(SphericalRefinement, NextDirectionsAreOrthonormalAndAlongTheMove) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> angle(0.0f, MaxAngle(1));
  for (int t = 0; t < 5000; ++t) {
    const Vec3 n = RandomUnit(rng);
    const Vec3 e1 = reference::Normalize(reference::Cross(n, RandomUnit(rng)));
    const Vec3 e2 = reference::Cross(n, e1);
    const Vec3 n2 = reference::SphericalMove(n, e1, e2, angle(rng), angle(rng));
    Vec3 f1{0, 0, 0}, f2{0, 0, 0};
    if (!reference::NextDirections(n, n2, &f1, &f2)) continue;
    const Vec3 move = reference::Normalize(Minus(n2, n));
    ASSERT_NEAR(reference::Dot(f1, move), 1.0f, 1e-5f);
    ASSERT_NEAR(reference::Dot(f2, f1), 0.0f, 1e-5f);
    ASSERT_NEAR(reference::Dot(f2, n2), 0.0f, 1e-5f);
    // e2 x n'' points along e1: a positive rotation about e2 moves n'' forward. (e1 is the
    // chord n'' - n, tilted out of the tangent plane at n'' by half the turned angle, at most
    // 20 deg here, so the product is at least cos 20 deg.)
    const Vec3 forward = reference::Cross(f2, n2);
    ASSERT_GT(reference::Dot(forward, f1), 0.93f);
  }
  // No direction from a zero move.
  const Vec3 n{0, 0, -1};
  Vec3 f1{1, 0, 0}, f2{0, 1, 0};
  EXPECT_FALSE(reference::NextDirections(n, n, &f1, &f2));
  EXPECT_EQ(f1.x, 1.0f);
}

// A 64 x 128 reference whose instance is a vertical strip of columns 24..39: at the pixel
// (31, 64) the level-0 window (radius 5) lies inside the strip (nearest boundary 7 pixels
// away, so with deformed_where crossing it stays square), while the level-2 window crosses the
// strip's sides and deforms. Every pixel carries a fronto-parallel plane whose depth grows
// with y only (a colour shift of a sample moves x, never y), so the interval's ends are the
// depths of the patch's top and bottom sample rows.
struct StripScene {
  static constexpr int kWidth = 64, kHeight = 128;
  std::vector<float> gray;
  LabelMap labels;
  Camera camera;
  std::vector<float> planes;  // 4 floats per pixel

  static float DepthAtRow(float row) { return 10.0f + 0.01f * row; }

  StripScene() {
    camera.width = kWidth;
    camera.height = kHeight;
    camera.K << 100, 0, kWidth / 2.0, 0, 100, kHeight / 2.0, 0, 0, 1;
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> texture(0.0f, 255.0f);
    gray.resize(kWidth * kHeight);
    for (float& g : gray) g = texture(rng);
    labels.width = kWidth;
    labels.height = kHeight;
    labels.labels.resize(kWidth * kHeight);
    planes.resize(4 * kWidth * kHeight);
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const size_t i = static_cast<size_t>(y) * kWidth + x;
        labels.labels[i] = x >= 24 && x <= 39 ? 1 : 2;
        // n = (0, 0, -1) faces the camera; d = -n . X = z, the depth everywhere on the pixel.
        planes[4 * i + 0] = 0.0f;
        planes[4 * i + 1] = 0.0f;
        planes[4 * i + 2] = -1.0f;
        planes[4 * i + 3] = DepthAtRow(static_cast<float>(y));
      }
    }
  }
};

// The extent of a patch's sample rows along y, in level-`level` pixels, written out from
// DESIGN §3.3 (L_v = 2L (d_u + d_d) / S clipped to [min_side, 4L], rows spread over L_v,
// centre shifted by the paper's ((d_d - d_u) / (d_u + d_d)) L_v / 2, clipped to keep p inside).
struct RowExtent {
  float top = 0, bottom = 0;
};

RowExtent DeformedRows(const std::array<uint8_t, 4>& b, float L, float min_side, int per_axis) {
  const float dl = b[0], dr = b[1], du = b[2], dd = b[3];
  const float sum = dl + dr + du + dd;
  const float Lh = std::clamp(2.0f * L * (dl + dr) / sum, min_side, 4.0f * L);
  const float Lv = std::clamp(2.0f * L * (du + dd) / sum, min_side, 4.0f * L);
  int nv = per_axis;
  if (Lh != Lv) {
    const int nh = std::clamp(static_cast<int>(std::rint(per_axis * std::sqrt(Lh / Lv))), 1, per_axis * per_axis);
    nv = std::max(1, per_axis * per_axis / nh);
  }
  const float half = 0.5f * Lv - 0.5f;
  const float cy = std::clamp((dd - du) / (du + dd) * 0.5f * Lv, -half, half);
  const float reach = nv > 1 ? 0.5f * (Lv - 1.0f) : 0.0f;
  return {cy - reach, cy + reach};
}

TEST(SphericalRefinement, DepthIntervalReadsTheDeformedPatchOfItsLevel) {
  const StripScene scene;
  PatchMatchOptions options = FullSdMvsOptions();
  options.deformed_offset = "paper";
  ASSERT_EQ(options.deformed_where, "crossing");
  PatchMatchInput in;
  in.ref.camera = scene.camera;
  in.ref.gray = scene.gray.data();
  PatchMatchView source = in.ref;
  source.camera.t = Eigen::Vector3d(-0.5, 0, 0);
  in.sources = {source};
  in.depth_min = 5;
  in.depth_max = 20;
  in.labels = &scene.labels;
  const PackedProblem packed = PackProblem(in, options);
  ASSERT_GE(packed.boundary_levels, kSphericalRounds);  // the refinement's levels are packed
  const reference::ProblemView pb = reference::MakeProblemView(packed, options);
  const int x = 31, y = 64;
  const reference::RefPatch patch = reference::BuildRefPatch(pb, x, y);
  const float depth = StripScene::DepthAtRow(y);
  const float L = static_cast<float>(2 * options.window_radius + 1);
  const int per_axis = pb.window.SamplesPerAxis();

  // Level 0: the window lies inside the strip and stays square: rows y +- 5.
  float lo = 0, hi = 0;
  reference::PatchDepthInterval(pb, patch, scene.planes.data(), x, y, 0, depth, &lo, &hi);
  EXPECT_FLOAT_EQ(lo, StripScene::DepthAtRow(y - 5));
  EXPECT_FLOAT_EQ(hi, StripScene::DepthAtRow(y + 5));

  // Level 2: the level's own boundary distances shape the patch; its rows, scaled by 4.
  const std::array<uint8_t, 4> b = pb.boundaries.at(2)[static_cast<size_t>(y >> 2) * (StripScene::kWidth >> 2) + (x >> 2)];
  ASSERT_LT(std::min(b[0], b[1]), options.window_radius);  // the level-2 window crosses the strip
  const RowExtent rows = DeformedRows(b, L, options.deformed_min_side, per_axis);
  const int top = y + static_cast<int>(std::rint(rows.top * 4.0f));
  const int bottom = y + static_cast<int>(std::rint(rows.bottom * 4.0f));
  reference::PatchDepthInterval(pb, patch, scene.planes.data(), x, y, 2, depth, &lo, &hi);
  EXPECT_FLOAT_EQ(lo, StripScene::DepthAtRow(top));
  EXPECT_FLOAT_EQ(hi, StripScene::DepthAtRow(bottom));
  // The level-0 square scaled by 4 would reach rows y +- 20: the deformed level-2 patch is
  // taller here (the strip runs the image's height), so the interval is wider.
  EXPECT_LT(top, y - 20);
  EXPECT_GT(bottom, y + 20);
}

TEST(SphericalRefinement, KernelMovesMatchTwin) {
  const auto devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  const std::vector<std::string> files = {"common.cl",  "cost.cl",      "problem.cl",
                                          "view_selection.cl", "refine.cl", "test_blocks.cl"};
  const std::string options =
      "-cl-std=CL1.2 -DNUM_SOURCES=2 -DNUM_VIEW_SAMPLES=15 -DWINDOW_RADIUS=5 -DWINDOW_STEP=2 "
      "-DSIGMA_SPATIAL=5.0f -DSIGMA_COLOR=3.0f";
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> angle(0.0f, MaxAngle(1));
  const int n = 256;
  // Per item: n, e1, e2 (from n), theta1, theta2.
  std::vector<cl_float4> normals(n), axes1(n), axes2(n);
  std::vector<Vec3> want_move(n), want_e1(n), want_e2(n);
  std::vector<int> want_ok(n);
  for (int i = 0; i < n; ++i) {
    const Vec3 v = RandomUnit(rng);
    const Vec3 e1 = reference::Normalize(reference::Cross(v, RandomUnit(rng)));
    const Vec3 e2 = reference::Cross(v, e1);
    const float t1 = angle(rng), t2 = angle(rng);
    normals[i] = {{v.x, v.y, v.z, t1}};
    axes1[i] = {{e1.x, e1.y, e1.z, t2}};
    axes2[i] = {{e2.x, e2.y, e2.z, 0}};
    want_move[i] = reference::SphericalMove(v, e1, e2, t1, t2);
    want_e1[i] = {0, 0, 0};
    want_e2[i] = {0, 0, 0};
    want_ok[i] = reference::NextDirections(v, want_move[i], &want_e1[i], &want_e2[i]);
  }
  for (const DeviceInfo& device : devices) {
    ocl::ClContext ctx(device);
    const std::string exact = CorrectlyRoundedOption(ctx.device());
    cl::Program& program = ctx.Program(files, options + exact, test::TestKernelSources());
    auto upload = [&](const std::vector<cl_float4>& v) {
      return cl::Buffer(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, n * sizeof(cl_float4),
                        const_cast<cl_float4*>(v.data()));
    };
    cl::Buffer dn = upload(normals), d1 = upload(axes1), d2 = upload(axes2);
    cl::Buffer dout(ctx.context(), CL_MEM_WRITE_ONLY, 3 * n * sizeof(cl_float4));
    cl::Kernel kernel = ctx.Kernel(program, "TestSphericalMove");
    kernel.setArg(0, dn);
    kernel.setArg(1, d1);
    kernel.setArg(2, d2);
    kernel.setArg(3, dout);
    ctx.Launch(kernel, cl::NDRange(n), cl::NullRange);
    std::vector<cl_float4> out(3 * n);
    ctx.queue().enqueueReadBuffer(dout, CL_TRUE, 0, out.size() * sizeof(cl_float4), out.data());
    // Same float operations in the same order (contraction off) and correctly rounded
    // division and sqrt: the same bits; a device without correctly rounded sqrt may differ
    // in the last bits of a normalisation (1e-6 relative on unit vectors).
    auto expect_same = [&](float got, float want, int i) {
      if (exact.empty()) {
        EXPECT_NEAR(got, want, 1e-6f) << i;
      } else {
        EXPECT_EQ(got, want) << i;
      }
    };
    for (int i = 0; i < n; ++i) {
      expect_same(out[3 * i].s[0], want_move[i].x, i);
      expect_same(out[3 * i].s[1], want_move[i].y, i);
      expect_same(out[3 * i].s[2], want_move[i].z, i);
      ASSERT_EQ(static_cast<int>(out[3 * i].s[3]), want_ok[i]) << i;
      if (!want_ok[i]) continue;
      expect_same(out[3 * i + 1].s[0], want_e1[i].x, i);
      expect_same(out[3 * i + 1].s[1], want_e1[i].y, i);
      expect_same(out[3 * i + 1].s[2], want_e1[i].z, i);
      expect_same(out[3 * i + 2].s[0], want_e2[i].x, i);
      expect_same(out[3 * i + 2].s[1], want_e2[i].y, i);
      expect_same(out[3 * i + 2].s[2], want_e2[i].z, i);
    }
  }
}

}  // namespace
}  // namespace sdmvs
