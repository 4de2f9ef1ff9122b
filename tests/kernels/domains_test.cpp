// The propagation domains (kernels/domains.cl): the load-balanced work-group search, the
// serial per-pixel scan and the C++ twin must pick identical winners — exact equality, since
// all three compare the same stored floats and break ties by the lowest candidate index — on
// random cost fields (with many ties) and random boundary distances (random domain lengths),
// for ACMMP's fixed domains and the deformed ones, with 1 and 3 levels, on every device.
#include <gtest/gtest.h>

#include <random>

#include "cl/context.h"
#include "mvs/depth/patch_match_programs.h"
#include "mvs/reference/domain_reference.h"
#include "test_support.h"

namespace sdmvs {
namespace {

struct Field {
  int width, height;
  std::vector<float> costs;
  std::vector<uint16_t> labels;
  reference::DomainLevels levels;
};

Field RandomField(int width, int height, uint32_t seed) {
  Field f{width, height, {}, {}, {}};
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> level(0, 12);
  f.costs.resize(static_cast<size_t>(width) * height);
  for (auto& c : f.costs) c = 0.15f * level(rng);  // few distinct values: many ties
  f.labels.assign(f.costs.size(), 1);
  std::uniform_int_distribution<int> ux(0, width - 1), uy(0, height - 1), ul(1, 5);
  for (int r = 0; r < 25; ++r) {  // rectangles of other labels
    const int x0 = ux(rng), y0 = uy(rng), w = ux(rng) / 2 + 1, h = uy(rng) / 2 + 1, l = ul(rng);
    for (int y = y0; y < std::min(height, y0 + h); ++y)
      for (int x = x0; x < std::min(width, x0 + w); ++x) f.labels[y * width + x] = static_cast<uint16_t>(l);
  }
  std::uniform_int_distribution<int> ub(0, 255), small(0, 6);
  for (int l = 0; l < 3; ++l) {
    const int w = std::max(1, width >> l), h = std::max(1, height >> l);
    f.levels.width.push_back(w);
    f.levels.height.push_back(h);
    std::vector<std::array<uint8_t, 4>> b(static_cast<size_t>(w) * h);
    for (auto& v : b) {
      for (auto& d : v) d = static_cast<uint8_t>(rng() % 3 == 0 ? small(rng) : ub(rng));
    }
    f.levels.boundaries.push_back(b);
  }
  return f;
}

// The field of one domain variant: larger for the deformed domains, whose branches reach farther.
Field VariantField(bool deformed, uint32_t seed) {
  return RandomField(deformed ? 77 : 53, deformed ? 45 : 31, seed);
}

reference::DomainSettings Settings(bool deformed, int scales) {
  reference::DomainSettings settings;
  settings.deformed = deformed;
  settings.scales = scales;
  return settings;
}

// `evaluations`: the counters a SKIP_UNMATCHED program reads (0 = not searched); all 1 without.
std::vector<int> RunKernel(ocl::ClContext& ctx, const Field& f, const std::string& options, int color,
                           std::vector<uint32_t> evaluations = {}) {
  cl::Program& program = ctx.Program({"common.cl", "domains.cl"}, options);
  cl::Kernel k = ctx.Kernel(program, "DomainArgmin");
  std::vector<cl_uchar4> boundaries;
  cl_int offsets[4] = {0, 0, 0, 0};
  for (int l = 0; l < 3; ++l) {
    offsets[l] = static_cast<cl_int>(boundaries.size());
    for (const auto& b : f.levels.boundaries[l]) boundaries.push_back({{b[0], b[1], b[2], b[3]}});
  }
  const size_t n = f.costs.size();
  cl::Buffer d_costs(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, n * 4, const_cast<float*>(f.costs.data()));
  cl::Buffer d_labels(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, n * 2, const_cast<uint16_t*>(f.labels.data()));
  cl::Buffer d_bound(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, boundaries.size() * 4, boundaries.data());
  std::vector<int> winners(8 * n, -2);
  cl::Buffer d_winners(ctx.context(), CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, 8 * n * 4, winners.data());
  if (evaluations.empty()) evaluations.assign(n, 1u);
  cl::Buffer d_evals(ctx.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, n * 4, evaluations.data());
  SetDomainKernelArgs(k, d_costs, f.width, f.height, d_labels, d_bound,
                      {f.levels.width[0], f.levels.width[1], f.levels.width[2]},
                      {f.levels.height[0], f.levels.height[1], f.levels.height[2]},
                      {offsets[0], offsets[1], offsets[2]}, d_winners, d_evals);
  k.setArg(8, cl_int(color));
  ctx.Launch(k, DomainGlobalSize(f.width, f.height), DomainLocalSize());
  ctx.queue().enqueueReadBuffer(d_winners, CL_TRUE, 0, 8 * n * 4, winners.data());
  return winners;
}

std::string Options(bool deformed, int scales, bool serial, bool skip = false) {
  std::string s = std::string("-cl-std=CL1.2 ") + (deformed ? "-DPROPAGATION_DEFORMED" : "-DPROPAGATION_ACMMP") +
                  " -DPROP_SCALES=" + std::to_string(scales) + " -DPROP_PATCH_SIDE=47 -DDOMAIN_TILE=" +
                  std::to_string(kDomainTile) + " -DDOMAIN_CHUNK=" + std::to_string(kDomainChunk);
  if (serial) s += " -DDOMAIN_SEARCH_SERIAL";
  if (skip) s += " -DSKIP_UNMATCHED";
  return s;
}

TEST(Domains, CandidatesAreOfTheOtherColourAndSplitEvenly) {
  std::mt19937 rng(2);
  std::uniform_int_distribution<int> ub(0, 255);
  for (int trial = 0; trial < 500; ++trial) {
    const std::array<uint8_t, 4> b = {static_cast<uint8_t>(ub(rng)), static_cast<uint8_t>(ub(rng)),
                                      static_cast<uint8_t>(ub(rng)), static_cast<uint8_t>(ub(rng))};
    const auto ends = reference::BranchEnds(b, 47);
    for (int level = 0; level < 3; ++level) {
      int total_pair[4] = {0, 0, 0, 0};
      for (int d = 0; d < 8; ++d) {
        const auto part = reference::MakeDomainPart(ends, d, level, true);
        const int n = reference::DomainPartCount(part, true);
        total_pair[d / 2] += n;
        for (int k = 0; k < n; ++k) {
          const auto o = reference::DomainPartOffset(part, k, true);
          ASSERT_EQ((std::abs(o.x) + std::abs(o.y)) % 2, 1) << "same colour as the centre";
        }
      }
      // Opposite domains share their pair's candidates: the split loses or duplicates none.
      for (int pair = 0; pair < 4; ++pair) {
        const int expected = reference::BranchCount(ends[2 * pair]) + reference::BranchCount(ends[2 * pair + 1]);
        EXPECT_EQ(total_pair[pair], expected);
      }
    }
  }
  // A square instance keeps ACMMP's reach: 23.5 px per axis branch, 12 candidates.
  const auto ends = reference::BranchEnds({100, 100, 100, 100}, 47);
  EXPECT_FLOAT_EQ(ends[0].y, -23.5f);
  EXPECT_EQ(reference::BranchCount(ends[0]), 12);
  // A long horizontal instance stretches the horizontal branches and splits at the midpoint:
  // a pixel near the left end gets equal left and right domains.
  const auto e2 = reference::BranchEnds({10, 200, 5, 5}, 47);
  const auto left = reference::MakeDomainPart(e2, 2, 0, true);
  const auto right = reference::MakeDomainPart(e2, 3, 0, true);
  EXPECT_NEAR(reference::DomainPartCount(left, true), reference::DomainPartCount(right, true), 1);
}

TEST(Domains, BalancedSerialAndTwinPickIdenticalWinners) {
  const auto devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  for (const DeviceInfo& device : devices) {
    ocl::ClContext ctx(device);
    int seed = 0;
    for (bool deformed : {false, true}) {
      for (int scales : {1, 3}) {
        const Field f = VariantField(deformed, 100 + seed++);
        const reference::DomainSettings settings = Settings(deformed, scales);
        for (int color = 0; color < 2; ++color) {
          const auto twin = reference::DomainArgmin(f.costs, f.width, f.height, f.labels, f.levels, settings, color);
          const auto serial = RunKernel(ctx, f, Options(deformed, scales, true), color);
          const auto balanced = RunKernel(ctx, f, Options(deformed, scales, false), color);
          int found = 0, empty = 0;
          for (size_t i = 0; i < twin.size(); ++i) {
            ASSERT_EQ(serial[i], twin[i]) << device.Id() << " serial, deformed=" << deformed << " scales=" << scales << " entry " << i;
            ASSERT_EQ(balanced[i], twin[i]) << device.Id() << " balanced, deformed=" << deformed << " scales=" << scales << " entry " << i;
            found += twin[i] >= 0;
            empty += twin[i] == -1;
          }
          EXPECT_GT(found, 0);
          EXPECT_GT(empty, 0);
        }
      }
    }
  }
}

// SKIP_UNMATCHED: a pixel whose evaluation counter is 0 (unmatched, left alone by the update)
// is not searched and gets -1 in every domain; every other pixel's winners are those of the
// search without the switch, whose candidates still include the skipped pixels. Serial,
// balanced (whose walk must step over the skipped pixels' empty segments) and twin agree.
TEST(Domains, PixelsWithoutEvaluationsAreNotSearched) {
  const auto devices = test::TestDevices();
  SDMVS_SKIP_IF_MISSING(devices.empty(), "no OpenCL device");
  for (const DeviceInfo& device : devices) {
    ocl::ClContext ctx(device);
    int seed = 0;
    for (bool deformed : {false, true}) {
      const int scales = 3;
      const Field f = VariantField(deformed, 300 + seed++);
      std::mt19937 rng(7 + seed);
      std::vector<uint32_t> evaluations(f.costs.size());
      for (auto& e : evaluations) e = rng() % 3 == 0 ? 0u : 1u + rng() % 50;
      const reference::DomainSettings settings = Settings(deformed, scales);
      for (int color = 0; color < 2; ++color) {
        const auto all = reference::DomainArgmin(f.costs, f.width, f.height, f.labels, f.levels, settings, color);
        const auto twin = reference::DomainArgmin(f.costs, f.width, f.height, f.labels, f.levels, settings,
                                                  color, &evaluations);
        const auto serial = RunKernel(ctx, f, Options(deformed, scales, true, true), color, evaluations);
        const auto balanced = RunKernel(ctx, f, Options(deformed, scales, false, true), color, evaluations);
        int skipped = 0, searched = 0;
        for (size_t i = 0; i < twin.size(); ++i) {
          const size_t pixel = i / 8;
          const bool own_colour = static_cast<int>((pixel % f.width + pixel / f.width) & 1) == color;
          if (own_colour && evaluations[pixel] == 0) {
            ASSERT_EQ(twin[i], -1) << "entry " << i;
            skipped += i % 8 == 0;
          } else {
            ASSERT_EQ(twin[i], all[i]) << "entry " << i;
            searched += own_colour && i % 8 == 0;
          }
          ASSERT_EQ(serial[i], twin[i]) << device.Id() << " serial, deformed=" << deformed << " entry " << i;
          ASSERT_EQ(balanced[i], twin[i]) << device.Id() << " balanced, deformed=" << deformed << " entry " << i;
        }
        EXPECT_GT(skipped, 100);
        EXPECT_GT(searched, skipped);  // a third of the counters are 0
      }
    }
  }
}

}  // namespace
}  // namespace sdmvs
