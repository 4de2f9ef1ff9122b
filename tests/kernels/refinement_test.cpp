// Spherical gradient refinement (DESIGN §3.7): the Rodrigues rotation keeps |n| = 1 for any
// axis, a move by theta1 then theta2 never turns n by more than theta1 + theta2, and the next
// directions follow the last move. The kernel's RotateRodrigues is compared with the twin.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cl/context.h"
#include "mvs/reference/geometry_reference.h"
#include "test_support.h"

namespace sdmvs {
namespace {

using reference::Vec3;

Vec3 RandomUnit(std::mt19937& rng) {
  std::normal_distribution<float> g;
  return reference::Normalize({g(rng), g(rng), g(rng)});
}

TEST(SphericalRefinement, RodriguesKeepsNormAndBoundsTheAngle) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> angle(0.0f, 20.0f * 3.14159265f / 180.0f);
  for (int t = 0; t < 10000; ++t) {
    const Vec3 n = RandomUnit(rng);
    const Vec3 axis = RandomUnit(rng);  // not perpendicular to n: the full formula is needed
    const Vec3 r = reference::RotateRodrigues(n, axis, angle(rng));
    ASSERT_NEAR(std::sqrt(reference::Dot(r, r)), 1.0f, 1e-6f);
    // Axes perpendicular to n, as the refinement draws them.
    Vec3 e1 = reference::Normalize(reference::Cross(n, RandomUnit(rng)));
    Vec3 e2 = reference::Cross(n, e1);
    const float t1 = angle(rng), t2 = angle(rng);
    const Vec3 n2 = reference::SphericalMove(n, e1, e2, t1, t2);
    ASSERT_NEAR(std::sqrt(reference::Dot(n2, n2)), 1.0f, 1e-6f);
    const float turned = std::acos(std::clamp(reference::Dot(n, n2), -1.0f, 1.0f));
    ASSERT_LE(turned, t1 + t2 + 1e-4f);
    // Next round: e1 along the move, e2 perpendicular to it and to n''.
    reference::NextDirections(n, n2, &e1, &e2);
    const Vec3 move = reference::Normalize({n2.x - n.x, n2.y - n.y, n2.z - n.z});
    ASSERT_NEAR(reference::Dot(e1, move), 1.0f, 1e-5f);
    ASSERT_NEAR(reference::Dot(e2, e1), 0.0f, 1e-5f);
    ASSERT_NEAR(reference::Dot(e2, n2), 0.0f, 1e-5f);
  }
}

TEST(SphericalRefinement, KernelRotationMatchesTwin) {
  const auto devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  // The kernel under test is kernels/common.cl's RotateRodrigues itself.
  const std::string source = ocl::EmbeddedKernelSources().at("common.cl") + R"(
    __kernel void Rotate(__global const float4* v, __global const float4* k, __global float4* out) {
      const int i = get_global_id(0);
      const float3 r = RotateRodrigues(v[i].xyz, k[i].xyz, k[i].w);
      out[i] = (float4)(r, 0.0f);
    })";
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> angle(-1.0f, 1.0f);
  const int n = 256;
  std::vector<cl_float4> v(n), k(n);
  for (int i = 0; i < n; ++i) {
    const Vec3 a = RandomUnit(rng), b = RandomUnit(rng);
    v[i] = {{a.x, a.y, a.z, 0}};
    k[i] = {{b.x, b.y, b.z, angle(rng)}};
  }
  for (const DeviceInfo& device : devices) {
    ocl::ClContext ctx(device);
    cl::Program& program = ctx.ProgramFromSource(source, "-cl-std=CL1.2");
    cl::Buffer dv(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, n * sizeof(cl_float4), v.data());
    cl::Buffer dk(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, n * sizeof(cl_float4), k.data());
    cl::Buffer dout(ctx.context(), CL_MEM_WRITE_ONLY, n * sizeof(cl_float4));
    cl::Kernel kernel = ctx.Kernel(program, "Rotate");
    kernel.setArg(0, dv);
    kernel.setArg(1, dk);
    kernel.setArg(2, dout);
    ctx.Launch(kernel, cl::NDRange(n), cl::NDRange(64));
    std::vector<cl_float4> out(n);
    ctx.queue().enqueueReadBuffer(dout, CL_TRUE, 0, n * sizeof(cl_float4), out.data());
    for (int i = 0; i < n; ++i) {
      const Vec3 want = reference::RotateRodrigues({v[i].s[0], v[i].s[1], v[i].s[2]},
                                                   {k[i].s[0], k[i].s[1], k[i].s[2]}, k[i].s[3]);
      EXPECT_NEAR(out[i].s[0], want.x, 1e-5f);
      EXPECT_NEAR(out[i].s[1], want.y, 1e-5f);
      EXPECT_NEAR(out[i].s[2], want.z, 1e-5f);
    }
  }
}

}  // namespace
}  // namespace sdmvs
