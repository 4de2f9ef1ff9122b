// Each PatchMatch building block, run as an OpenCL kernel on every device present, against its
// scalar C++ twin in src/mvs/reference/. Tolerances: bit-exact for the integer RNG and the
// uniform floats derived from it (both use the same integer arithmetic and one exact
// conversion); relative 1e-4 for single float evaluations (DESIGN §1), which leaves room for
// a few ulps of exp/sqrt/sin differences between a device's builtins and libm; domain winners
// exactly equal (they compare the same stored floats).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <random>
#include <sstream>

#include <Eigen/Geometry>

#include "cl/context.h"
#include "mvs/depth/pyramid.h"
#include "mvs/reference/cost_reference.h"
#include "mvs/reference/geometry_reference.h"
#include "mvs/reference/math_reference.h"
#include "mvs/reference/rng_reference.h"
#include "mvs/reference/view_selection_reference.h"
#include "mvs/depth/source_params.h"
#include "test_support.h"

namespace sdmvs {
namespace {

constexpr int kSources = 3;

const std::vector<std::string> kFiles = {"common.cl", "cost.cl", "problem.cl", "view_selection.cl",
                                         "refine.cl", "propagate.cl", "init.cl", "filter.cl",
                                         "test_blocks.cl"};

std::string Options() {
  return "-cl-std=CL1.2 -DNUM_SOURCES=" + std::to_string(kSources) +
         " -DNUM_VIEW_SAMPLES=15 -DWINDOW_RADIUS=5 -DWINDOW_STEP=2 -DSIGMA_SPATIAL=5.0f "
         "-DSIGMA_COLOR=3.0f";
}

template <typename T>
cl::Buffer Upload(ocl::ClContext& ctx, const std::vector<T>& v) {
  return cl::Buffer(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                    std::max<size_t>(v.size(), 1) * sizeof(T), const_cast<T*>(v.data()));
}

template <typename T>
std::vector<T> Download(ocl::ClContext& ctx, const cl::Buffer& b, size_t n) {
  std::vector<T> v(n);
  ctx.queue().enqueueReadBuffer(b, CL_TRUE, 0, n * sizeof(T), v.data());
  return v;
}

void ExpectRelative(float kernel, float twin, float tol, const std::string& what) {
  const float scale = std::max(1.0f, std::fabs(twin));
  EXPECT_LE(std::fabs(kernel - twin), tol * scale) << what << ": kernel " << kernel << " twin " << twin;
}

// Two cameras looking at a textured scene about 5 units away with a 0.5 unit baseline.
struct TwoViews {
  Camera ref, src;
  TwoViews() {
    ref.width = src.width = 64;
    ref.height = src.height = 48;
    ref.K << 60, 0, 32.3, 0, 61, 23.8, 0, 0, 1;
    src.K << 58, 0, 31.1, 0, 59, 24.6, 0, 0, 1;
    const Eigen::AngleAxisd rot(0.08, Eigen::Vector3d(0.2, 1, 0.1).normalized());
    src.R = rot.toRotationMatrix();
    src.t = Eigen::Vector3d(-0.5, 0.05, 0.02);
  }
};

reference::Intrinsics RefK(const Camera& c) {
  return {static_cast<float>(c.fx()), static_cast<float>(c.fy()), static_cast<float>(c.cx()),
          static_cast<float>(c.cy())};
}

std::vector<float> TexturedImage(int w, int h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 255);
  std::vector<float> img(static_cast<size_t>(w) * h);
  for (auto& v : img) v = u(rng);
  return img;
}

class KernelBlocks : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override {
    devices_ = test::TestDevices();
    SDMVS_SKIP_IF_MISSING(devices_.empty(), "no OpenCL device");
  }
  std::vector<DeviceInfo> devices_;
};

TEST(KernelBlocks, PhiloxAndStreamsAreBitExact) {
  for (const DeviceInfo& device : test::TestDevices()) {
    ocl::ClContext ctx(device);
    cl::Program& program = ctx.Program(kFiles, Options(), test::TestKernelSources());
    std::vector<cl_uint4> counters(64);
    for (int i = 0; i < 64; ++i) {
      counters[i] = {{static_cast<cl_uint>(i * 7919u), 0xFFFFFFFFu - i, static_cast<cl_uint>(i << 16), 12345u}};
    }
    cl::Buffer in = Upload(ctx, counters);
    cl::Buffer out(ctx.context(), CL_MEM_WRITE_ONLY, 64 * sizeof(cl_uint4));
    cl::Kernel k = ctx.Kernel(program, "TestPhilox");
    k.setArg(0, in);
    k.setArg(1, cl_uint2{{0xDEADBEEFu, 0x01234567u}});
    k.setArg(2, out);
    ctx.Launch(k, cl::NDRange(64), cl::NDRange(64));
    const auto got = Download<cl_uint4>(ctx, out, 64);
    for (int i = 0; i < 64; ++i) {
      const auto want = reference::Philox4x32(
          {counters[i].s[0], counters[i].s[1], counters[i].s[2], counters[i].s[3]}, {0xDEADBEEFu, 0x01234567u});
      for (int c = 0; c < 4; ++c) ASSERT_EQ(got[i].s[c], want[c]) << device.Id() << " item " << i;
    }
    // Known answer of Philox4x32-10 (Random123 test vector: counter 0, key 0).
    const auto zero = reference::Philox4x32({0, 0, 0, 0}, {0, 0});
    EXPECT_EQ(zero[0], 0x6627e8d5u);
    EXPECT_EQ(zero[1], 0xe169c58du);
    EXPECT_EQ(zero[2], 0xbc57ac4cu);
    EXPECT_EQ(zero[3], 0x9b00dbd8u);

    const int draws = 9;
    cl::Buffer floats(ctx.context(), CL_MEM_WRITE_ONLY, 64 * draws * sizeof(float));
    cl::Kernel s = ctx.Kernel(program, "TestStream");
    s.setArg(0, cl_uint(42));
    s.setArg(1, cl_uint(7));
    s.setArg(2, cl_uint(3));
    s.setArg(3, cl_uint(11));
    s.setArg(4, cl_uint(2));
    s.setArg(5, cl_int(draws));
    s.setArg(6, floats);
    ctx.Launch(s, cl::NDRange(64), cl::NDRange(64));
    const auto values = Download<float>(ctx, floats, 64 * draws);
    for (int i = 0; i < 64; ++i) {
      reference::RandomStream twin(42, 7, 3, i, 11, 2);
      for (int d = 0; d < draws; ++d) {
        const float want = twin.NextUniform();
        ASSERT_EQ(values[i * draws + d], want) << device.Id();
        ASSERT_GE(want, 0.0f);
        ASSERT_LT(want, 1.0f);
      }
    }
  }
}

// BuildRefPatch takes its bilateral weights from PortableExp8; it must give the bits of the
// scalar PortableExp and of the twin lane by lane, including the range ends, 0, NaN, +-inf.
TEST(KernelBlocks, PortableExpOnEightLanesIsTheScalarOne) {
  std::vector<float> x = {-86.0f, std::nextafter(-86.0f, -100.0f), 88.0f, std::nextafter(88.0f, 100.0f),
                          0.0f, -0.0f, std::nanf(""), -INFINITY, INFINITY, 1e-30f, -1e-30f, 0.5f, -0.5f,
                          -0.34657359f, 0.34657359f, -1.0f};
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> wide(-100.0f, 100.0f), weights(-12.0f, 0.0f);
  while (x.size() < 512) x.push_back(x.size() % 2 ? wide(rng) : weights(rng));
  const int items = static_cast<int>(x.size()) / 8;
  for (const DeviceInfo& device : test::TestDevices()) {
    ocl::ClContext ctx(device);
    cl::Program& program = ctx.Program(kFiles, Options(), test::TestKernelSources());
    cl::Buffer d_x = Upload(ctx, x);
    cl::Buffer out8(ctx.context(), CL_MEM_WRITE_ONLY, x.size() * sizeof(float));
    cl::Buffer out1(ctx.context(), CL_MEM_WRITE_ONLY, x.size() * sizeof(float));
    cl::Kernel k = ctx.Kernel(program, "TestExp");
    k.setArg(0, d_x);
    k.setArg(1, out8);
    k.setArg(2, out1);
    ctx.Launch(k, cl::NDRange(items), cl::NDRange(1));
    const auto v8 = Download<float>(ctx, out8, x.size());
    const auto v1 = Download<float>(ctx, out1, x.size());
    for (size_t i = 0; i < x.size(); ++i) {
      const float want = reference::PortableExp(x[i]);
      if (std::isnan(want)) {
        EXPECT_TRUE(std::isnan(v8[i]) && std::isnan(v1[i])) << device.Id() << " x=" << x[i];
        continue;
      }
      uint32_t a, b, c;
      std::memcpy(&a, &v8[i], 4);
      std::memcpy(&b, &v1[i], 4);
      std::memcpy(&c, &want, 4);
      ASSERT_EQ(a, c) << device.Id() << " PortableExp8 at x=" << x[i];
      ASSERT_EQ(b, c) << device.Id() << " PortableExp at x=" << x[i];
    }
    EXPECT_EQ(v8[0], reference::PortableExp(-86.0f));
    EXPECT_EQ(v8[1], 0.0f);
    EXPECT_EQ(v8[3], INFINITY);
  }
}

TEST(KernelBlocks, HomographyDepthAndBilinearMatchTwinAndDoublePrecision) {
  const TwoViews views;
  const auto params = PackSourceParams(views.ref, views.src);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> uu(0, 64), uv(0, 48), un(-0.4f, 0.4f), ud(3, 8);
  const int n = 128;
  std::vector<cl_float4> planes(n);
  std::vector<cl_float2> uvs(n);
  const reference::Intrinsics K = RefK(views.ref);
  for (int i = 0; i < n; ++i) {
    reference::Vec3 normal = reference::Normalize({un(rng), un(rng), -1.0f});
    uvs[i] = {{uu(rng), uv(rng)}};
    const float d = reference::PlaneDistance(K, normal, uvs[i].s[0], uvs[i].s[1], ud(rng));
    planes[i] = {{normal.x, normal.y, normal.z, d}};
  }
  // Double-precision check of the homography: the plane point seen from the source.
  for (int i = 0; i < n; ++i) {
    const reference::Vec4 p{planes[i].s[0], planes[i].s[1], planes[i].s[2], planes[i].s[3]};
    const auto h = reference::PlaneHomography(params.data(), p);
    const auto q = reference::ApplyHomography(h, uvs[i].s[0], uvs[i].s[1]);
    const double depth = reference::DepthFromPlane(K, p, uvs[i].s[0], uvs[i].s[1]);
    const Eigen::Vector3d Xr = views.ref.K.inverse() * Eigen::Vector3d(uvs[i].s[0], uvs[i].s[1], 1) * depth;
    const Eigen::Vector3d X = views.ref.R.transpose() * (Xr - views.ref.t);
    const Eigen::Vector2d want = views.src.Project(X);
    EXPECT_NEAR(q.x, want.x(), 2e-3);
    EXPECT_NEAR(q.y, want.y(), 2e-3);
  }
  const std::vector<float> image = TexturedImage(64, 48, 9);
  for (const DeviceInfo& device : test::TestDevices()) {
    ocl::ClContext ctx(device);
    cl::Program& program = ctx.Program(kFiles, Options(), test::TestKernelSources());
    cl::Buffer d_params = Upload(ctx, std::vector<float>(params.begin(), params.end()));
    cl::Buffer d_planes = Upload(ctx, planes);
    cl::Buffer d_uv = Upload(ctx, uvs);
    cl::Buffer out(ctx.context(), CL_MEM_WRITE_ONLY, n * 14 * sizeof(float));
    cl::Kernel k = ctx.Kernel(program, "TestGeometry");
    k.setArg(0, cl_float4{{K.fx, K.fy, K.cx, K.cy}});
    k.setArg(1, d_params);
    k.setArg(2, d_planes);
    k.setArg(3, d_uv);
    k.setArg(4, out);
    ctx.Launch(k, cl::NDRange(n), cl::NDRange(64));
    const auto got = Download<float>(ctx, out, n * 14);
    for (int i = 0; i < n; ++i) {
      const reference::Vec4 p{planes[i].s[0], planes[i].s[1], planes[i].s[2], planes[i].s[3]};
      const auto h = reference::PlaneHomography(params.data(), p);
      for (int c = 0; c < 9; ++c) ExpectRelative(got[i * 14 + c], h[c], 1e-4f, "h");
      const auto q = reference::ApplyHomography(h, uvs[i].s[0], uvs[i].s[1]);
      ExpectRelative(got[i * 14 + 9], q.x, 1e-4f, "u'");
      ExpectRelative(got[i * 14 + 10], q.y, 1e-4f, "v'");
      const float depth = reference::DepthFromPlane(K, p, uvs[i].s[0], uvs[i].s[1]);
      ExpectRelative(got[i * 14 + 12], depth, 1e-4f, "depth");
      ExpectRelative(got[i * 14 + 13], p.w, 1e-4f, "plane distance round trip");
    }
    // Bilinear sampling, including points outside the image (clamped).
    std::vector<cl_float2> pts(n);
    std::uniform_real_distribution<float> wide(-5, 70);
    for (auto& pt : pts) pt = {{wide(rng), wide(rng) * 0.75f}};
    cl::Buffer d_img = Upload(ctx, image);
    cl::Buffer d_pts = Upload(ctx, pts);
    cl::Buffer samples(ctx.context(), CL_MEM_WRITE_ONLY, n * sizeof(float));
    cl::Kernel b = ctx.Kernel(program, "TestBilinear");
    b.setArg(0, d_img);
    b.setArg(1, 64);
    b.setArg(2, 48);
    b.setArg(3, d_pts);
    b.setArg(4, samples);
    ctx.Launch(b, cl::NDRange(n), cl::NDRange(64));
    const auto s = Download<float>(ctx, samples, n);
    for (int i = 0; i < n; ++i) {
      ExpectRelative(s[i], reference::SampleBilinear(image.data(), 64, 48, pts[i].s[0], pts[i].s[1]), 1e-5f, "bilinear");
    }
  }
  // Bilinear at pixel centres returns the pixel exactly.
  EXPECT_EQ(reference::SampleBilinear(image.data(), 64, 48, 10.5f, 20.5f), image[20 * 64 + 10]);
}

// C_pc's Laplacians (common.cl LaplacianAt, SampleLaplacianBilinear) against the twin, bit for
// bit, and against the analytic Laplacian of a quadratic: f = x^2 + 2 y^2 has the 4-neighbour
// Laplacian 2 + 4 = 6 at every interior pixel, so its bilinear samples away from the border
// are 6 too; at the left border the clamped neighbour gives f(1) - f(0) + 4 = 5 at x = 0.
TEST(KernelBlocks, LaplacianMatchesTwinAndTheAnalyticCase) {
  const int W = 64, H = 48, n = 256;
  std::mt19937 rng(7);
  std::vector<cl_float2> pts(n), inner(n);
  std::uniform_real_distribution<float> wide(-5, 70);
  for (auto& pt : pts) pt = {{wide(rng), wide(rng) * 0.75f}};
  std::uniform_real_distribution<float> u(1.5f, W - 2.5f), v(1.5f, H - 2.5f);
  for (auto& pt : inner) pt = {{u(rng), v(rng)}};
  const std::vector<float> textured = TexturedImage(W, H, 3);
  std::vector<float> quadratic(W * H);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) quadratic[y * W + x] = static_cast<float>(x * x + 2 * y * y);
  }
  EXPECT_EQ(reference::LaplacianAt(quadratic.data(), W, H, 0, 10), 5.0f);
  for (const DeviceInfo& device : test::TestDevices()) {
    ocl::ClContext ctx(device);
    cl::Program& program = ctx.Program(kFiles, Options(), test::TestKernelSources());
    auto run = [&](const std::vector<float>& image, const std::vector<cl_float2>& at) {
      cl::Buffer d_img = Upload(ctx, image);
      cl::Buffer d_pts = Upload(ctx, at);
      cl::Buffer out(ctx.context(), CL_MEM_WRITE_ONLY, 2 * at.size() * sizeof(float));
      cl::Kernel k = ctx.Kernel(program, "TestLaplacian");
      k.setArg(0, d_img);
      k.setArg(1, W);
      k.setArg(2, H);
      k.setArg(3, d_pts);
      k.setArg(4, out);
      ctx.Launch(k, cl::NDRange(at.size()), cl::NDRange(64));
      return Download<float>(ctx, out, 2 * at.size());
    };
    // Gray levels: the values reach a few hundred, so 1e-3 is a few float ulps.
    const auto got = run(textured, pts);
    for (int i = 0; i < n; ++i) {
      const int x = std::clamp(static_cast<int>(pts[i].s[0]), 0, W - 1);
      const int y = std::clamp(static_cast<int>(pts[i].s[1]), 0, H - 1);
      EXPECT_NEAR(got[2 * i], reference::SampleLaplacianBilinear(textured.data(), W, H, pts[i].s[0], pts[i].s[1]), 1e-3f)
          << device.name << " " << i;
      EXPECT_NEAR(got[2 * i + 1], reference::LaplacianAt(textured.data(), W, H, x, y), 1e-3f) << device.name << " " << i;
    }
    const auto analytic = run(quadratic, inner);
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(analytic[2 * i], 6.0f, 1e-3f) << inner[i].s[0] << ", " << inner[i].s[1];
      EXPECT_EQ(analytic[2 * i + 1], 6.0f);
    }
  }
}

TEST(KernelBlocks, BilateralNccAndGeometricCostMatchTwin) {
  const TwoViews views;
  const auto params = PackSourceParams(views.ref, views.src);
  const reference::Intrinsics K = RefK(views.ref);
  const int W = 64, H = 48;
  std::vector<float> ref_image = TexturedImage(W, H, 1);
  const std::vector<float> src_image = TexturedImage(W, H, 2);
  // A flat region in the reference to exercise the variance guard.
  for (int y = 0; y < 12; ++y) for (int x = 0; x < 12; ++x) ref_image[y * W + x] = 100.0f;
  std::vector<float> src_depth(W * H);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> udepth(4, 6);
  for (auto& d : src_depth) d = udepth(rng);
  for (int i = 0; i < 40; ++i) src_depth[i * 13] = 0.0f;  // invalid source depths
  const int n = 256;
  std::vector<cl_int2> pixels(n);
  std::vector<cl_float4> planes(n);
  std::uniform_int_distribution<int> px(0, W - 1), py(0, H - 1);
  std::uniform_real_distribution<float> un(-0.5f, 0.5f), ud(3, 8);
  for (int i = 0; i < n; ++i) {
    pixels[i] = {{px(rng), py(rng)}};
    const auto normal = reference::Normalize({un(rng), un(rng), -1.0f});
    planes[i] = {{normal.x, normal.y, normal.z,
                  reference::PlaneDistance(K, normal, pixels[i].s[0] + 0.5f, pixels[i].s[1] + 0.5f, ud(rng))}};
  }
  // Double-precision check of the twin's reprojection error (the kernel is held to the twin
  // below): the plane point to the source, its depth there, and back into the reference.
  int geom_checked = 0;
  for (int i = 0; i < n; ++i) {
    const int x = pixels[i].s[0], y = pixels[i].s[1];
    const reference::Vec4 p{planes[i].s[0], planes[i].s[1], planes[i].s[2], planes[i].s[3]};
    const double u = x + 0.5, v = y + 0.5;
    const double depth = reference::DepthFromPlane(K, p, static_cast<float>(u), static_cast<float>(v));
    const Eigen::Vector3d X = views.ref.R.transpose() *
                              (views.ref.K.inverse() * Eigen::Vector3d(u, v, 1) * depth - views.ref.t);
    const Eigen::Vector2d q = views.src.Project(X);
    // Away from the image border and from pixel edges, where float and double may pick
    // different source pixels.
    const double fx = q.x() - std::floor(q.x()), fy = q.y() - std::floor(q.y());
    if (!(q.x() >= 1 && q.x() < W - 1 && q.y() >= 1 && q.y() < H - 1) || fx < 1e-3 || fx > 1 - 1e-3 ||
        fy < 1e-3 || fy > 1 - 1e-3) {
      continue;
    }
    const float ds = src_depth[static_cast<int>(q.y()) * W + static_cast<int>(q.x())];
    if (!(ds > 0)) continue;
    const Eigen::Vector3d Y = views.src.R.transpose() *
                              (views.src.K.inverse() * Eigen::Vector3d(q.x(), q.y(), 1) * ds - views.src.t);
    const Eigen::Vector2d back = views.ref.Project(Y);
    const double want = std::min(std::hypot(u - back.x(), v - back.y()), 3.0);
    const float got = reference::GeometricCost(K, x, y, p, params.data(), src_depth.data(), W, H, 3.0f);
    EXPECT_NEAR(got, want, 2e-3) << "pixel " << x << "," << y;
    ++geom_checked;
  }
  EXPECT_GT(geom_checked, n / 4);

  struct Config {
    int scales;
    bool deformed;
    float min_side;     // DEFORMED_MIN_SIDE
    bool paper_offset;  // DEFORMED_OFFSET_PAPER
    bool only_crossing = false;       // DEFORM_ONLY_CROSSING
    bool multiscale_gate = false;     // MULTISCALE_MAX_VARIANCE at the median level-0 variance
  };
  for (const Config config : {Config{1, false, 3, true}, Config{3, false, 3, true},
                              Config{3, true, 3, true}, Config{2, true, 11, true},
                              Config{2, true, 11, false}, Config{2, true, 11, false, true},
                              Config{3, true, 11, true, true, true}, Config{2, false, 3, true, false, true}}) {
    reference::WindowParams window;
    window.scales = config.scales;
    window.deformed = config.deformed;
    window.min_side = config.min_side;
    window.paper_offset = config.paper_offset;
    window.only_crossing = config.only_crossing;
    const Pyramid ref = BuildPyramid(ref_image.data(), W, H, config.scales);
    const Pyramid src = BuildPyramid(src_image.data(), W, H, config.scales);
    std::vector<float> images = ref.data;
    images.insert(images.end(), src.data.begin(), src.data.end());
    // The finite tail float PatchMatch packs too: SampleCorner8's paired read of a level's
    // last pixel (weighted by 0) reaches one float past the source's last level.
    images.push_back(0.0f);
    std::vector<int> info(24, 0);
    std::vector<std::vector<std::array<uint8_t, 4>>> boundaries(config.scales);
    std::vector<cl_uchar4> packed_boundaries;
    std::uniform_int_distribution<int> ub(0, 60);
    for (int l = 0; l < config.scales; ++l) {
      info[3 * l] = ref.levels[l].width;
      info[3 * l + 1] = ref.levels[l].height;
      info[3 * l + 2] = static_cast<int>(ref.levels[l].offset);
      info[12 + 3 * l] = src.levels[l].width;
      info[12 + 3 * l + 1] = src.levels[l].height;
      info[12 + 3 * l + 2] = static_cast<int>(ref.data.size() + src.levels[l].offset);
      info[9 + l] = static_cast<int>(packed_boundaries.size());
      for (int i = 0; i < ref.levels[l].width * ref.levels[l].height; ++i) {
        std::array<uint8_t, 4> b;
        for (auto& v : b) v = static_cast<uint8_t>(rng() % 4 == 0 ? 0 : ub(rng));
        boundaries[l].push_back(b);
        packed_boundaries.push_back({{b[0], b[1], b[2], b[3]}});
      }
    }
    info[12 + 9] = 0;  // source depth map offset
    if (config.multiscale_gate) {
      // The median level-0 variance of the sampled windows: about half the pixels use level 0
      // alone, the others every level, so both branches run.
      std::vector<float> vars;
      for (int i = 0; i < n; ++i) {
        vars.push_back(reference::BuildRefPatch(ref, boundaries, pixels[i].s[0], pixels[i].s[1], window)[0].var);
      }
      std::nth_element(vars.begin(), vars.begin() + n / 2, vars.end());
      window.multiscale_max_variance = vars[n / 2];
    }
    std::string options = "-cl-std=CL1.2 -DNUM_SOURCES=" + std::to_string(kSources) +
                          " -DNUM_VIEW_SAMPLES=15 -DWINDOW_RADIUS=5 -DWINDOW_STEP=2 -DSIGMA_SPATIAL=5.0f "
                          "-DSIGMA_COLOR=3.0f -DCOST_SCALES=" + std::to_string(config.scales);
    if (config.deformed) {
      options += " -DCOST_PATCH_DEFORMED -DDEFORMED_MIN_SIDE=" + std::to_string(config.min_side) + "f";
      if (config.paper_offset) options += " -DDEFORMED_OFFSET_PAPER";
      if (config.only_crossing) options += " -DDEFORM_ONLY_CROSSING";
    }
    if (config.multiscale_gate) {
      std::ostringstream define;
      define << std::setprecision(9) << window.multiscale_max_variance;
      options += " -DMULTISCALE_MAX_VARIANCE=" + define.str() + "f";
    }
    reference::WindowParams square = window;
    square.deformed = false;
    int max_cost_count = 0, geom_capped = 0, stretched = 0, kept_square = 0, one_level = 0;
    for (const DeviceInfo& device : test::TestDevices()) {
      ocl::ClContext ctx(device);
      cl::Program& program = ctx.Program(kFiles, options, test::TestKernelSources());
      cl::Buffer d_images = Upload(ctx, images);
      cl::Buffer d_params = Upload(ctx, std::vector<float>(params.begin(), params.end()));
      cl::Buffer d_info = Upload(ctx, info);
      cl::Buffer d_bound = Upload(ctx, packed_boundaries);
      cl::Buffer d_depth = Upload(ctx, src_depth);
      cl::Buffer d_pixels = Upload(ctx, pixels);
      cl::Buffer d_planes = Upload(ctx, planes);
      cl::Buffer out(ctx.context(), CL_MEM_WRITE_ONLY, 2 * n * sizeof(float));
      cl::Kernel k = ctx.Kernel(program, "TestCosts");
      int a = 0;
      k.setArg(a++, d_images);
      k.setArg(a++, cl_float4{{K.fx, K.fy, K.cx, K.cy}});
      k.setArg(a++, d_params);
      k.setArg(a++, d_info);
      k.setArg(a++, d_bound);
      k.setArg(a++, d_depth);
      k.setArg(a++, 3.0f);
      k.setArg(a++, d_pixels);
      k.setArg(a++, d_planes);
      k.setArg(a++, out);
      ctx.Launch(k, cl::NDRange(n), cl::NDRange(64));
      const auto got = Download<float>(ctx, out, 2 * n);
      for (int i = 0; i < n; ++i) {
        const int x = pixels[i].s[0], y = pixels[i].s[1];
        const reference::Vec4 p{planes[i].s[0], planes[i].s[1], planes[i].s[2], planes[i].s[3]};
        const auto patch = reference::BuildRefPatch(ref, boundaries, x, y, window);
        const float want = reference::SourceCost(patch, window, x, y, p, params.data(), src);
        ExpectRelative(got[2 * i], want, 1e-4f, "ncc cost");
        const float geom = reference::GeometricCost(K, x, y, p, params.data(), src_depth.data(), W, H, 3.0f);
        ExpectRelative(got[2 * i + 1], geom, 1e-4f, "geometric cost");
        max_cost_count += want == reference::kCostMax;
        geom_capped += geom == 3.0f;
        stretched += patch[0].ox.size() != 36u;
        one_level += patch.size() == 1u;
        if (config.only_crossing) {
          // A window that stays inside the instance at level 0 keeps the square layout there.
          const auto& b = boundaries[0][y * W + x];
          if (*std::min_element(b.begin(), b.end()) >= 5) {
            const auto plain = reference::BuildRefPatch(ref, boundaries, x, y, square);
            EXPECT_EQ(patch[0].ox, plain[0].ox);
            EXPECT_EQ(patch[0].oy, plain[0].oy);
            ++kept_square;
          }
        }
      }
    }
    if (config.only_crossing) EXPECT_GT(kept_square, 0);
    if (config.multiscale_gate) {
      EXPECT_GT(one_level, 0);
      EXPECT_LT(one_level, n * static_cast<int>(test::TestDevices().size()));
    }
    // The sample must exercise both branches of each term (and deformation where enabled).
    EXPECT_GT(max_cost_count, 0);
    EXPECT_GT(geom_capped, 0);
    if (config.deformed) EXPECT_GT(stretched, 0);
  }
}

TEST(KernelBlocks, MinimalPatchShiftKeepsThePatchInsideTheInstance) {
  // Twin only (the kernel's copy is compared through WindowLayout in CostTermsMatchTwin).
  // A patch reaching 5 px either side, far from every boundary: not moved.
  EXPECT_EQ(reference::MinimalPatchShift(40, 90, 5), 0.0f);
  EXPECT_EQ(reference::MinimalPatchShift(5, 5, 5), 0.0f);
  // 2 px from the left boundary: moved right until its left end is on the boundary.
  EXPECT_FLOAT_EQ(reference::MinimalPatchShift(2, 50, 5), 3.0f);
  EXPECT_FLOAT_EQ(reference::MinimalPatchShift(50, 0, 5), -5.0f);
  // An instance 6 px wide (2 before, 3 after): centred on it.
  EXPECT_FLOAT_EQ(reference::MinimalPatchShift(2, 3, 5), 0.5f);
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> ud(0, 255);
  std::uniform_real_distribution<float> ur(0.0f, 22.0f);
  for (int t = 0; t < 10000; ++t) {
    const float neg = static_cast<float>(ud(rng)), pos = static_cast<float>(ud(rng)), reach = ur(rng);
    const float shift = reference::MinimalPatchShift(neg, pos, reach);
    ASSERT_LE(std::fabs(shift), reach + 1e-5f);  // the pixel stays inside the patch
    if (neg + pos >= 2 * reach) {                // wide enough: the patch fits, and the
      ASSERT_GE(shift - reach, -neg - 1e-4f);    // shift is the smallest that makes it fit
      ASSERT_LE(shift + reach, pos + 1e-4f);
      ASSERT_LE(std::fabs(shift), std::max({0.0f, reach - neg, reach - pos}) + 1e-4f);
    }
  }
}

TEST(KernelBlocks, DeformedWindowKeepsSquareForSquareInstancesAndBudget) {
  reference::WindowParams window;
  window.deformed = true;
  std::vector<float> ox, oy, dist;
  reference::WindowLayout({20, 20, 20, 20}, window, &ox, &oy, &dist);
  ASSERT_EQ(ox.size(), 36u);
  EXPECT_FLOAT_EQ(ox[0], -5.0f);
  EXPECT_FLOAT_EQ(ox[5], 5.0f);
  EXPECT_FLOAT_EQ(oy[0], -5.0f);
  // Near the left edge of a wide, flat instance: stretched horizontally, moved right, the
  // pixel still inside, never more samples than the square patch.
  reference::WindowLayout({1, 120, 4, 4}, window, &ox, &oy, &dist);
  EXPECT_LE(ox.size(), 36u);
  const float min_x = *std::min_element(ox.begin(), ox.end());
  const float max_x = *std::max_element(ox.begin(), ox.end());
  const float max_y = *std::max_element(oy.begin(), oy.end());
  EXPECT_LE(min_x, 0.5f);
  EXPECT_GT(max_x, 15.0f);
  // Not thinner than the square patch (min_side 11 = L): the rows still span -5..5.
  EXPECT_NEAR(max_y, 5.0f, 1e-4f);
  // DESIGN's clip at 3 instead: a 3-pixel sliver.
  {
    reference::WindowParams sliver = window;
    sliver.min_side = 3.0f;
    std::vector<float> sx, sy, sd;
    reference::WindowLayout({1, 120, 4, 4}, sliver, &sx, &sy, &sd);
    EXPECT_LE(*std::max_element(sy.begin(), sy.end()), 1.0f + 1e-4f);
  }
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> ub(0, 255);
  for (int t = 0; t < 1000; ++t) {
    reference::WindowLayout({static_cast<uint8_t>(ub(rng)), static_cast<uint8_t>(ub(rng)),
                             static_cast<uint8_t>(ub(rng)), static_cast<uint8_t>(ub(rng))},
                            window, &ox, &oy, &dist);
    ASSERT_LE(ox.size(), 36u);
    ASSERT_GE(ox.size(), 1u);
    ASSERT_LE(*std::min_element(ox.begin(), ox.end()), 0.5f + 1e-4f);
    ASSERT_GE(*std::max_element(ox.begin(), ox.end()), -0.5f - 1e-4f);
  }
}

TEST(KernelBlocks, NccOfIdenticalWindowsIsZeroAndOfInvertedIsTwo) {
  // Twin only, against closed-form values: identity homography onto the same image.
  const int W = 32, H = 32;
  const std::vector<float> image = TexturedImage(W, H, 4);
  std::vector<float> inverted(image.size());
  for (size_t i = 0; i < image.size(); ++i) inverted[i] = 255.0f - image[i];
  const reference::WindowParams window;
  const reference::Mat3 identity = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const Pyramid pyramid = BuildPyramid(image.data(), W, H, 1);
  const auto patch = reference::BuildRefPatch(pyramid, {}, 16, 16, window);
  EXPECT_NEAR(reference::BilateralNccCost(patch, 0, 16, 16, identity, image.data(), W, H), 0.0f, 1e-4f);
  EXPECT_NEAR(reference::BilateralNccCost(patch, 0, 16, 16, identity, inverted.data(), W, H), 2.0f, 1e-4f);
  float sum = 0;
  for (float w : patch[0].weight) sum += w;
  EXPECT_NEAR(sum, 1.0f, 1e-6f);
  EXPECT_EQ(patch[0].weight.size(), 36u);
}

TEST(KernelBlocks, ViewWeightsMatchTwinExactly) {
  const int n = 200;
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> uc(0.0f, 2.0f), up(0.0f, 3.6f);
  std::vector<float> costs(n * 8 * kSources), priors(n * kSources);
  for (auto& c : costs) c = uc(rng) * uc(rng) * 0.7f;
  for (auto& p : priors) p = up(rng);
  for (int k = 0; k < kSources; ++k) priors[k] = 0.0f;  // item 0: no prior at all => sum 0
  for (const DeviceInfo& device : test::TestDevices()) {
    ocl::ClContext ctx(device);
    cl::Program& program = ctx.Program(kFiles, Options(), test::TestKernelSources());
    cl::Buffer d_costs = Upload(ctx, costs);
    cl::Buffer d_priors = Upload(ctx, priors);
    cl::Buffer out(ctx.context(), CL_MEM_WRITE_ONLY, n * (kSources + 1) * sizeof(float));
    for (int iteration : {0, 2}) {
      cl::Kernel k = ctx.Kernel(program, "TestViewWeights");
      k.setArg(0, d_costs);
      k.setArg(1, d_priors);
      k.setArg(2, cl_int(iteration));
      k.setArg(3, cl_uint(17));
      k.setArg(4, cl_uint(0));
      k.setArg(5, out);
      ctx.Launch(k, cl::NDRange(n), cl::NDRange(8));
      const auto got = Download<float>(ctx, out, n * (kSources + 1));
      int nonzero = 0;
      for (int i = 0; i < n; ++i) {
        std::vector<float> c(costs.begin() + i * 8 * kSources, costs.begin() + (i + 1) * 8 * kSources);
        std::vector<float> p(priors.begin() + i * kSources, priors.begin() + (i + 1) * kSources);
        reference::RandomStream stream(17, 0, 0, i, iteration, 1);
        std::vector<float> w;
        const float sum = reference::ViewWeights(c, p, kSources, 15, iteration, &stream, &w);
        for (int j = 0; j < kSources; ++j) ASSERT_EQ(got[i * (kSources + 1) + j], w[j]) << "item " << i;
        ASSERT_EQ(got[i * (kSources + 1) + kSources], sum);
        if (sum > 0) {
          ++nonzero;
          EXPECT_EQ(sum, 15.0f);
        }
      }
      EXPECT_EQ(got[kSources], 0.0f);  // item 0 has no prior
      EXPECT_GT(nonzero, n / 2);
    }
  }
}

TEST(KernelBlocks, RandomAndPerturbedNormalsMatchTwin) {
  const TwoViews views;
  const reference::Intrinsics K = RefK(views.ref);
  const int n = 128;
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> uu(0, 64), un(-0.6f, 0.6f);
  std::vector<cl_float2> uvs(n);
  std::vector<cl_float4> normals(n);
  for (int i = 0; i < n; ++i) {
    uvs[i] = {{uu(rng), uu(rng) * 0.75f}};
    const auto nn = reference::Normalize({un(rng), un(rng), -1.0f});
    normals[i] = {{nn.x, nn.y, nn.z, 0.0f}};
  }
  const float max_angle = 0.02f * 3.14159265f;
  for (const DeviceInfo& device : test::TestDevices()) {
    ocl::ClContext ctx(device);
    cl::Program& program = ctx.Program(kFiles, Options(), test::TestKernelSources());
    cl::Buffer d_uv = Upload(ctx, uvs);
    cl::Buffer d_n = Upload(ctx, normals);
    cl::Buffer out(ctx.context(), CL_MEM_WRITE_ONLY, n * 6 * sizeof(float));
    cl::Kernel k = ctx.Kernel(program, "TestNormals");
    k.setArg(0, cl_float4{{K.fx, K.fy, K.cx, K.cy}});
    k.setArg(1, cl_uint(99));
    k.setArg(2, cl_uint(1));
    k.setArg(3, d_uv);
    k.setArg(4, d_n);
    k.setArg(5, max_angle);
    k.setArg(6, out);
    ctx.Launch(k, cl::NDRange(n), cl::NDRange(64));
    const auto got = Download<float>(ctx, out, n * 6);
    for (int i = 0; i < n; ++i) {
      reference::RandomStream s(99, 1, 3, i, 7, 2);
      const auto ray = reference::PixelRay(K, uvs[i].s[0], uvs[i].s[1]);
      const auto a = reference::RandomNormal(&s, ray);
      const reference::Vec3 nn{normals[i].s[0], normals[i].s[1], normals[i].s[2]};
      const auto b = reference::PerturbNormal(&s, nn, ray, max_angle);
      ExpectRelative(got[6 * i + 0], a.x, 1e-5f, "random n.x");
      ExpectRelative(got[6 * i + 1], a.y, 1e-5f, "random n.y");
      ExpectRelative(got[6 * i + 2], a.z, 1e-5f, "random n.z");
      ExpectRelative(got[6 * i + 3], b.x, 1e-4f, "perturbed n.x");
      ExpectRelative(got[6 * i + 4], b.y, 1e-4f, "perturbed n.y");
      ExpectRelative(got[6 * i + 5], b.z, 1e-4f, "perturbed n.z");
      EXPECT_LE(reference::Dot(a, ray), 0.0f);  // faces the camera
      // Three rotations of at most max_angle/2 each move n by less than 1.5 * max_angle.
      EXPECT_GT(reference::Dot(b, nn), std::cos(1.5f * max_angle));
    }
  }
}

TEST(KernelBlocks, MedianFilterMatchesTwin) {
  const int W = 23, H = 17;
  const TwoViews views;
  const reference::Intrinsics K = RefK(views.ref);
  std::mt19937 rng(31);
  std::uniform_real_distribution<float> ud(2, 9), un(-0.3f, 0.3f), uc(0, 1);
  std::vector<cl_float4> planes(W * H);
  std::vector<float> costs(W * H);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const auto n = reference::Normalize({un(rng), un(rng), -1.0f});
      planes[y * W + x] = {{n.x, n.y, n.z, reference::PlaneDistance(K, n, x + 0.5f, y + 0.5f, ud(rng))}};
      costs[y * W + x] = uc(rng) < 0.1f ? 0.0f : uc(rng);  // some pixels skip the filter
    }
  }
  for (const DeviceInfo& device : test::TestDevices()) {
    ocl::ClContext ctx(device);
    cl::Program& program = ctx.Program(kFiles, Options(), test::TestKernelSources());
    cl::Buffer d_planes(ctx.context(), CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, planes.size() * sizeof(cl_float4), planes.data());
    cl::Buffer d_costs = Upload(ctx, costs);
    cl::Kernel k = ctx.Kernel(program, "CheckerboardMedianFilter");
    k.setArg(0, W);
    k.setArg(1, H);
    k.setArg(2, cl_float4{{K.fx, K.fy, K.cx, K.cy}});
    k.setArg(3, d_planes);
    k.setArg(4, d_costs);
    k.setArg(5, 0.001f);
    k.setArg(6, cl_int(0));
    ctx.Launch(k, cl::NDRange(16, 20), cl::NDRange(8, 4));
    const auto got = Download<cl_float4>(ctx, d_planes, W * H);
    static const int off[20][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-3, 0}, {3, 0}, {0, -3}, {0, 3}, {-5, 0}, {5, 0},
                                   {0, -5}, {0, 5}, {-1, -2}, {1, -2}, {-1, 2}, {1, 2}, {-2, -1}, {2, -1}, {-2, 1}, {2, 1}};
    auto depth_of = [&](const cl_float4& p, int x, int y) {
      return reference::DepthFromPlane(K, {p.s[0], p.s[1], p.s[2], p.s[3]}, x + 0.5f, y + 0.5f);
    };
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        const int i = y * W + x;
        const bool filtered = ((x + y) & 1) == 0 && costs[i] >= 0.001f;
        if (!filtered) {
          ASSERT_EQ(got[i].s[3], planes[i].s[3]) << "pixel " << x << "," << y << " must be untouched";
          continue;
        }
        std::vector<float> values = {depth_of(planes[i], x, y)};
        for (const auto& o : off) {
          const int xx = x + o[0], yy = y + o[1];
          if (xx >= 0 && xx < W && yy >= 0 && yy < H) values.push_back(depth_of(planes[yy * W + xx], xx, yy));
        }
        ExpectRelative(depth_of(got[i], x, y), reference::CheckerboardMedian(values), 1e-4f, "median depth");
        EXPECT_EQ(got[i].s[0], planes[i].s[0]);  // normal kept
      }
    }
  }
}

}  // namespace
}  // namespace sdmvs
