// Per-kernel agreement of every OpenCL device present with the scalar C++ reference: each
// PatchMatch step (init, cost terms, domain argmin, checkerboard update with view selection and
// refinement, median filter, export) runs on both from one shared state, for every switch
// combination, in a photometric and (defaults, full SD-MVS) a geometric pass.
//
// Kernels and twins do the same IEEE-754 operations in the same order: no contraction into
// FMAs, exp/sin/cos from +, -, *, rint (kernels/common.cl PortableExp/PortableSinCos and
// src/mvs/reference/math_reference.h), explicit dot/cross/normalize, and correctly rounded
// division and sqrt (-cl-fp32-correctly-rounded-divide-sqrt where the device reports it). So on
// a CPU device (PoCL) every step's output must be bit-identical to the twin's: that is checked
// exactly. Other devices (GPUs) may still differ where they flush subnormals or their compiler
// rounds otherwise; for them the statistical bounds below apply, sized from float32 rounding
// (unit roundoff u = 6e-8): a bilateral NCC cost sums 36 weighted products of gray levels at
// homography-mapped positions, so a few ulps in its inputs move it by ~1e-6 (measured on PoCL
// before the portable math: <= 7e-6, planes <= 3e-7 relative) — costs within 1e-4 absolute
// (the DESIGN §1 tolerance for one evaluation) at >= 99.9 % of the pixels and within 1e-3 at
// all (init and cost terms score random planes, some at grazing angles where the homography
// amplifies ulps ~100x: 2.7e-4 measured with FMAs and libm exp); planes the same within 1e-4
// relative depth and per normal component. A step decides by comparing costs (argmin over
// candidates, accept if cheaper, view draws against a cumulative sum): where two candidates'
// costs lie within ~1e-6 rounding picks the other one; measured before the portable math on
// PoCL: 1 pixel in 3072 in one of the 7 configurations' update steps, so >= 99.5 % the same. A
// real mismatch between kernel and twin (a missing term, a different draw) moves these shares
// well below 90 %.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <random>
#include <set>

#include "cl/context.h"
#include "mvs/depth/pass_inputs.h"
#include "mvs/depth/patch_match_kernels.h"
#include "mvs/depth/problem_packing.h"
#include "mvs/reference/patch_match_reference.h"
#include "mvs/reference/problem_reference.h"
#include "mvs/reference/update_reference.h"
#include "mvs/depth/step_agreement.h"
#include "sdmvs/mvs/depth/depth_stage.h"
#include "test_support.h"
#include "xdev_scene.h"

namespace sdmvs {
namespace {

void Print(const std::string& label, const std::vector<StepAgreement>& steps) {
  for (const StepAgreement& s : steps) {
    std::printf("%-34s %-13s pixels %6zu  same %.5f  cost<=1e-4 %.5f  selected %.5f  max dcost %.2e  max ddepth %.2e\n",
                label.c_str(), s.step.c_str(), s.pixels, s.SameShare(), s.CostWithinShare(),
                s.SelectedShare(), s.max_cost_diff, s.max_depth_diff);
  }
}

const StepAgreement& Find(const std::vector<StepAgreement>& steps, const std::string& name) {
  for (const StepAgreement& s : steps) {
    if (s.step == name) return s;
  }
  throw std::runtime_error("no step " + name);
}

void ExpectAgreement(const DeviceInfo& device, const std::string& label,
                     const std::vector<StepAgreement>& steps) {
  if (device.type == "cpu") {
    for (const StepAgreement& s : steps) {
      EXPECT_EQ(s.same, s.pixels) << label << " " << s.step << ": not bit-identical to the twin";
      EXPECT_EQ(s.max_cost_diff, 0.0) << label << " " << s.step;
      EXPECT_EQ(s.max_depth_diff, 0.0) << label << " " << s.step;
      if (s.step == "init" || s.step == "rescore" || s.step == "update") {
        EXPECT_EQ(s.same_selected, s.pixels) << label << " " << s.step;
      }
    }
    return;
  }
  for (const StepAgreement& s : steps) {
    EXPECT_GE(s.CostWithinShare(), 0.999) << label << " " << s.step;
    EXPECT_LE(s.max_cost_diff, 1e-3) << label << " " << s.step;
  }
  const StepAgreement& init = Find(steps, "init");  // planes straight from the RNG streams
  EXPECT_GE(init.SameShare(), 0.9999) << label;
  EXPECT_GE(init.SelectedShare(), 0.999) << label;
  // The domain argmin compares the very same stored floats: exact on every device.
  EXPECT_EQ(Find(steps, "domain_argmin").SameShare(), 1.0) << label;
  const StepAgreement& update = Find(steps, "update");
  EXPECT_GE(update.SameShare(), 0.995) << label;
  EXPECT_GE(update.SelectedShare(), 0.995) << label;
  // The median of the same 21 depths (each a few ulps apart) and the export.
  EXPECT_GE(Find(steps, "filter").SameShare(), 0.9999) << label;
  EXPECT_GE(Find(steps, "export").SameShare(), 0.9999) << label;
}

class StepAgreementTest : public ::testing::Test {
 protected:
  void SetUp() override {
    devices_ = test::TestDevices();
    SDMVS_SKIP_IF_MISSING(devices_.empty(), "no OpenCL device");
  }
  std::vector<DeviceInfo> devices_;
};

TEST_F(StepAgreementTest, PhotometricPassEverySwitch) {
  const std::string dir = test::TempDir();
  const Workspace ws = test::SmallSyntheticWorkspace(dir, 4, 64, 48);
  for (const DeviceInfo& device : devices_) {
    ocl::ClContext ctx(device);
    for (const auto& [name, options] : test::SwitchConfigurations()) {
      PassInputs inputs(ws, options, SegmentationOptions{});
      const PatchMatchInput in = inputs.Input(1, 0);
      const PackedProblem problem = PackProblem(in, options);
      KernelSteps kernel(ctx, options, problem);
      reference::ReferenceSteps twin(options, problem);
      const auto steps = CompareSteps(kernel, twin, problem, 2);
      const std::string label = device.Id() + " " + name;
      Print(label, steps);
      ExpectAgreement(device, label, steps);
    }
  }
}

TEST_F(StepAgreementTest, GeometricPassWithMStep) {
  const std::string dir = test::TempDir();
  const Workspace ws = test::SmallSyntheticWorkspace(dir, 4, 64, 48);
  for (const DeviceInfo& device : devices_) {
    for (PatchMatchOptions base : {test::FastOptions(), test::SdMvsOptions()}) {
      // Every part in the geometric steps (the masks included), not the baseline's subset.
      base.geom_parts = "same";
      PatchMatchOptions photometric = base;
      photometric.num_geom_passes = 0;
      DepthStageOptions stage = test::QuietDepthStage(device.Id());
      stage.overwrite = true;
      RunDepthStage(ws, photometric, stage);
      ocl::ClContext ctx(device);
      PassInputs inputs(ws, base, SegmentationOptions{});
      const PatchMatchInput in = inputs.Input(1, 1);
      const PackedProblem problem = PackProblem(in, base);
      EXPECT_EQ(problem.m_step, base.em == "on");
      KernelSteps kernel(ctx, base, problem);
      reference::ReferenceSteps twin(base, problem);
      const auto steps = CompareSteps(kernel, twin, problem, 1);
      const std::string label = device.Id() + (base.em == "on" ? " sd-mvs geometric" : " defaults geometric");
      Print(label, steps);
      ExpectAgreement(device, label, steps);
    }
  }
}

// The M-step's shortcut must be exact: InitKeepingTerms gives the state of Init and the terms
// of CostTerms on it, bit for bit, and Rescore under other weights gives what Init with those
// weights gives (planes, costs, selected views), without counting evaluations; on every device
// and on the twin, in a geometric pass (all three terms) and a photometric one.
TEST_F(StepAgreementTest, RescoreIsInitUnderTheNewWeights) {
  const std::string dir = test::TempDir();
  const Workspace ws = test::SmallSyntheticWorkspace(dir, 4, 64, 48);
  PatchMatchOptions options = test::SdMvsOptions();
  PatchMatchOptions photometric = options;
  photometric.num_geom_passes = 0;
  DepthStageOptions stage = test::QuietDepthStage(devices_.empty() ? "reference" : devices_[0].Id());
  stage.overwrite = true;
  RunDepthStage(ws, photometric, stage);
  const auto same_bits = [](const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
  };
  for (const int pass : {0, 1}) {
    PassInputs inputs(ws, options, SegmentationOptions{});
    const PatchMatchInput in = inputs.Input(1, pass);
    const PackedProblem problem = PackProblem(in, options);
    ASSERT_EQ(problem.geometric, pass == 1);
    const auto check = [&](PatchMatchSteps& steps) {
      SCOPED_TRACE(steps.Name() + " pass " + std::to_string(pass));
      const float w_ms = problem.weights[0], w_rp = problem.weights[1], w_pc = problem.weights[2];
      steps.SetWeights(w_ms, w_rp, w_pc);
      steps.Init();
      const HypothesisState plain = steps.ReadState();
      const std::vector<float> plain_terms = steps.CostTerms();
      const std::vector<float> kept_terms = steps.InitKeepingTerms();
      const HypothesisState kept = steps.ReadState();
      EXPECT_TRUE(same_bits(kept.planes, plain.planes));
      EXPECT_TRUE(same_bits(kept.costs, plain.costs));
      EXPECT_EQ(kept.selected, plain.selected);
      EXPECT_TRUE(same_bits(kept_terms, plain_terms));
      steps.SetWeights(w_ms, 1.5f * w_rp + 0.05f, 0.5f * w_pc + 0.05f);
      steps.Rescore();
      const HypothesisState rescored = steps.ReadState();
      steps.Init();
      const HypothesisState again = steps.ReadState();
      EXPECT_TRUE(same_bits(rescored.planes, again.planes));
      EXPECT_TRUE(same_bits(rescored.costs, again.costs));
      EXPECT_EQ(rescored.selected, again.selected);
      // The new weights change some costs: the rescore is not the old state passed through.
      EXPECT_FALSE(same_bits(rescored.costs, kept.costs));
      EXPECT_EQ(rescored.evaluations, kept.evaluations);  // Rescore scores nothing
    };
    reference::ReferenceSteps twin(options, problem);
    check(twin);
    for (const DeviceInfo& device : devices_) {
      ocl::ClContext ctx(device);
      KernelSteps kernel(ctx, options, problem);
      check(kernel);
    }
  }
}

// One colour-0 update of the kernel (`got`, from `state` with `winners`) against the twin
// scoring every pair (no reuse of equal planes, no skip of ruled-out sources): the pixels with
// the same plane, cost and views, and both evaluation counts.
struct UpdateAgainstFullScoring {
  size_t pixels = 0, same = 0;
  uint64_t evaluations = 0, full_evaluations = 0;
};

UpdateAgainstFullScoring CompareWithFullScoring(const HypothesisState& state, const std::vector<int>& winners,
                                                const HypothesisState& got, const PackedProblem& problem,
                                                const PatchMatchOptions& options) {
  const int W = problem.width, H = problem.height;
  reference::HypothesisBuffers h{state.planes, state.costs, state.selected, state.evaluations, winners};
  reference::UpdateSettings settings = reference::MakeUpdateSettings(options, problem.view_id);
  settings.reuse_equal_planes = false;
  settings.skip_ruled_out_sources = false;
  const reference::ProblemView pb = reference::MakeProblemView(problem, options);
  for (int y = 0; y < H; ++y) {
    for (int x = y & 1; x < W; x += 2) {
      reference::CheckerboardUpdatePixel(pb, settings, x, y, 0, RngIteration(problem.pass, 0, 0), &h);
    }
  }
  UpdateAgainstFullScoring r;
  r.pixels = static_cast<size_t>(W) * H;
  for (size_t i = 0; i < r.pixels; ++i) {
    r.same += std::memcmp(&got.planes[4 * i], &h.planes[4 * i], 4 * sizeof(float)) == 0 &&
              std::memcmp(&got.costs[i], &h.costs[i], sizeof(float)) == 0 && got.selected[i] == h.selected[i];
    r.evaluations += got.evaluations[i] - state.evaluations[i];
    r.full_evaluations += h.evaluations[i] - state.evaluations[i];
  }
  return r;
}

// CheckerboardUpdate scores a plane once when several domain winners, or the pixel itself,
// carry the same bits (propagation copies planes bit for bit), and copies that candidate's
// per-source costs. It must give bit for bit what scoring every candidate gives: the kernel on
// a state with many such copies against the twin with the reuse (and the skip of ruled-out
// sources) off, on CPU devices exactly
// (as ExpectAgreement), and it must skip evaluations. The copies: in every row, of each four
// colour-1 pixels the third takes the plane of the fourth and the second only its normal
// (which must not count as equal); every third colour-0 pixel takes the plane of its left
// neighbour (one of its own candidates' colour).
TEST_F(StepAgreementTest, EqualPlanesAreScoredOnce) {
  const std::string dir = test::TempDir();
  const Workspace ws = test::SmallSyntheticWorkspace(dir, 4, 64, 48);
  for (const DeviceInfo& device : devices_) {
    ocl::ClContext ctx(device);
    for (const PatchMatchOptions& options : {test::FastOptions(), test::SdMvsOptions()}) {
      PassInputs inputs(ws, options, SegmentationOptions{});
      const PatchMatchInput in = inputs.Input(1, 0);
      const PackedProblem problem = PackProblem(in, options);
      const int W = problem.width, H = problem.height;
      KernelSteps kernel(ctx, options, problem);
      kernel.Init();
      kernel.DomainArgmin(0);
      HypothesisState state = kernel.ReadState();
      const std::vector<int> winners = kernel.ReadWinners();
      auto copy_plane = [&](int to, int from) {
        for (int c = 0; c < 4; ++c) state.planes[4 * to + c] = state.planes[4 * from + c];
      };
      for (int y = 0; y < H; ++y) {
        // Sources are the colour-1 pixels with k % 4 == 3, which are left as they are.
        for (int x = (y & 1) ^ 1, k = 0; x + 4 < W; x += 2, ++k) {
          if (k % 4 == 2) copy_plane(y * W + x, y * W + x + 2);
          // Same normal, another distance (what a depth-only refinement step leaves): not equal.
          if (k % 4 == 1) {
            for (int c = 0; c < 3; ++c) state.planes[4 * (y * W + x) + c] = state.planes[4 * (y * W + x + 4) + c];
          }
        }
        for (int x = (y & 1), k = 0; x < W; x += 2, ++k) {
          if (x > 0 && k % 3 == 0) copy_plane(y * W + x, y * W + x - 1);
        }
      }
      kernel.WriteState(state);
      kernel.Update(0, 0);
      const HypothesisState got = kernel.ReadState();

      const UpdateAgainstFullScoring r = CompareWithFullScoring(state, winners, got, problem, options);
      const size_t N = r.pixels, same = r.same;
      const uint64_t evals_got = r.evaluations, evals_all = r.full_evaluations;
      const std::string label = device.Id() + " cost_scales " + std::to_string(options.cost_scales) +
                                (options.SkipsUnmatchedPixels() ? "" : " unskipped");
      std::printf("%s: %zu of %zu pixels the same; evaluations %llu (every candidate scored: %llu)\n",
                  label.c_str(), same, N, static_cast<unsigned long long>(evals_got),
                  static_cast<unsigned long long>(evals_all));
      if (device.type == "cpu") {
        EXPECT_EQ(same, N) << label;
      } else {
        EXPECT_GE(static_cast<double>(same) / N, 0.995) << label;
      }
      // A third of the colour-0 pixels hold their left neighbour's plane, which is scored
      // already when that neighbour wins a domain, and the colour-1 copies give winner pairs
      // with one plane; refinement's evaluations are the same either way. Measured on PoCL:
      // 2.9 % (FastOptions) and 7.5 % (SdMvsOptions) fewer evaluations.
      EXPECT_LT(static_cast<double>(evals_got), 0.99 * static_cast<double>(evals_all)) << label;
    }
  }
}

// A source is ruled out once three candidates cost more than BAD_MATCH_COST against it (its
// sampling probability is then 0), and the remaining candidates are not scored against it;
// when every source is ruled out, the weights fall back to the views used before and the
// skipped pairs those need are scored after all. Both must give bit for bit what scoring every
// pair gives. Sources 0 and 1 are made flat (every level one gray value, so every candidate
// costs COST_MAX against them) over the whole image, and every source over the right third, so
// that the left part exercises the skip and the right third the fallback: the kernel against
// the twin with every pair scored, exactly on CPU devices, with fewer evaluations.
TEST_F(StepAgreementTest, RuledOutSourcesAreScoredOnlyWhereTheWeightsNeedThem) {
  const std::string dir = test::TempDir();
  const Workspace ws = test::SmallSyntheticWorkspace(dir, 4, 64, 48);
  for (const DeviceInfo& device : devices_) {
    ocl::ClContext ctx(device);
    for (const PatchMatchOptions& options : {test::FastOptions(), test::SdMvsOptions()}) {
      PassInputs inputs(ws, options, SegmentationOptions{});
      PackedProblem problem = PackProblem(inputs.Input(1, 0), options);
      const int W = problem.width, H = problem.height;
      for (int j = 0; j < problem.num_sources; ++j) {
        const int* info = problem.info.data() + (1 + j) * kViewInfoStride;
        for (int level = 0; level < 3 && info[3 * level] > 0; ++level) {
          const int w = info[3 * level], h = info[3 * level + 1];
          const int from = j < 2 ? 0 : (2 * w) / 3;
          for (int y = 0; y < h; ++y) {
            for (int x = from; x < w; ++x) problem.images[info[3 * level + 2] + y * w + x] = 90.0f;
          }
        }
      }
      KernelSteps kernel(ctx, options, problem);
      kernel.Init();
      kernel.DomainArgmin(0);
      const HypothesisState state = kernel.ReadState();
      const std::vector<int> winners = kernel.ReadWinners();
      kernel.Update(0, 0);
      const HypothesisState got = kernel.ReadState();

      const UpdateAgainstFullScoring r = CompareWithFullScoring(state, winners, got, problem, options);
      const size_t N = r.pixels, same = r.same;
      const uint64_t evals_got = r.evaluations, evals_all = r.full_evaluations;
      const std::string label = device.Id() + (options.refine == "spherical" ? " sd-mvs" : " defaults");
      std::printf("%s: %zu of %zu pixels the same; evaluations %llu (every pair scored: %llu)\n",
                  label.c_str(), same, N, static_cast<unsigned long long>(evals_got),
                  static_cast<unsigned long long>(evals_all));
      if (device.type == "cpu") {
        EXPECT_EQ(same, N) << label;
      } else {
        EXPECT_GE(static_cast<double>(same) / N, 0.995) << label;
      }
      // Two of three sources flat everywhere: after three candidates each, 5 of the 8 are
      // skipped against them; the fallback on the right third scores some of those again.
      EXPECT_LT(static_cast<double>(evals_got), 0.9 * static_cast<double>(evals_all)) << label;
    }
  }
}

// A reference window flatter than MIN_REF_VARIANCE at every level costs COST_MAX against any
// plane and source, so BilateralNccCost decides it before sampling, SourceCost skips the
// homography, and such a pixel counts no evaluations (the temple's black background is ~20 % of
// its pixels). The left half of the reference, every level, is set to one gray value: the
// pixels whose window is flat at every level (by the twin's BuildRefPatch) must count 0
// evaluations after init and one update, the others some, and kernel and twin must agree on
// every pixel's count, plane and cost. With skip_unmatched (the defaults and the SD-MVS
// options) the update must leave the flat pixels it visits exactly as Init made them (plane,
// cost, views); without it (UnskippedOptions, with C_pc so that flat pixels' costs differ
// between planes) it searches them and moves most, as the twin does. The
// sample lanes Init writes per pixel (what the benchmarks' flop count multiplies) must be the
// twin's SampledLanes: 0 at flat pixels, one level's or several levels' lanes elsewhere.
TEST_F(StepAgreementTest, FlatWindowsAreNotSampledAndCountNoEvaluations) {
  const std::string dir = test::TempDir();
  const Workspace ws = test::SmallSyntheticWorkspace(dir, 4, 128, 96);
  for (const DeviceInfo& device : devices_) {
    ocl::ClContext ctx(device);
    // Unskipped with C_pc: a flat pixel's cost then differs between planes (2 w_ms + w_pc C_pc),
    // so the update that searches it moves it, and a kernel that skipped it would not.
    PatchMatchOptions searched = test::UnskippedOptions();
    searched.weight_pc = 0.2f;
    for (const PatchMatchOptions& options : {test::FastOptions(), test::SdMvsOptions(), searched}) {
      PassInputs inputs(ws, options, SegmentationOptions{});
      PackedProblem problem = PackProblem(inputs.Input(1, 0), options);
      const int W = problem.width, H = problem.height;
      const int flat_until = W / 2;  // level-0 columns [0, flat_until), every level
      for (int level = 0; level < 3 && problem.info[3 * level] > 0; ++level) {
        const int w = problem.info[3 * level], h = problem.info[3 * level + 1];
        for (int y = 0; y < h; ++y) {
          for (int x = 0; x < (flat_until >> level); ++x) problem.images[problem.info[3 * level + 2] + y * w + x] = 100.0f;
        }
      }
      KernelSteps kernel(ctx, options, problem);
      kernel.Init();
      const HypothesisState init = kernel.ReadState();
      const std::vector<uint16_t> lanes = kernel.ReadSampleLanes();
      kernel.DomainArgmin(0);
      const std::vector<int> winners = kernel.ReadWinners();
      kernel.Update(0, 0);
      const HypothesisState got = kernel.ReadState();

      reference::HypothesisBuffers h{init.planes, init.costs, init.selected, init.evaluations, winners};
      const reference::UpdateSettings settings = reference::MakeUpdateSettings(options, problem.view_id);
      const reference::ProblemView pb = reference::MakeProblemView(problem, options);
      for (int y = 0; y < H; ++y) {
        for (int x = y & 1; x < W; x += 2) {
          reference::CheckerboardUpdatePixel(pb, settings, x, y, 0, RngIteration(problem.pass, 0, 0), &h);
        }
      }
      // Flat pixels: every level of the twin's reference window is flat. Those this update
      // visited (colour 0) and left as Init made them: with skip_unmatched all of them.
      // The sample lanes Init wrote: the twin's SampledLanes of the pixel's window, 0 at the flat
      // pixels; with cost scales gated by texture, both one level's and several levels' lanes occur.
      uint64_t flat_evals = 0, textured_evals = 0;
      size_t flat = 0, differ = 0, flat_updated = 0, flat_kept = 0, lanes_differ = 0;
      std::set<uint16_t> lane_counts;
      for (int y = 0; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
          const size_t i = static_cast<size_t>(y) * W + x;
          const reference::RefPatch patch = reference::BuildRefPatch(pb, x, y);
          lanes_differ += lanes[i] != reference::SampledLanes(patch, pb.window.min_ref_variance);
          lane_counts.insert(lanes[i]);
          if (!reference::Matchable(patch, pb.window.min_ref_variance)) {
            ++flat;
            flat_evals += got.evaluations[i];
            if ((x + y) % 2 == 0) {
              ++flat_updated;
              flat_kept += std::memcmp(&got.planes[4 * i], &init.planes[4 * i], 4 * sizeof(float)) == 0 &&
                           std::memcmp(&got.costs[i], &init.costs[i], sizeof(float)) == 0 &&
                           got.selected[i] == init.selected[i];
            }
          } else {
            textured_evals += got.evaluations[i];
          }
          differ += got.evaluations[i] != h.evaluations[i] ||
                    std::memcmp(&got.planes[4 * i], &h.planes[4 * i], 4 * sizeof(float)) != 0 ||
                    std::memcmp(&got.costs[i], &h.costs[i], sizeof(float)) != 0;
        }
      }
      const std::string label = device.Id() + " cost_scales " + std::to_string(options.cost_scales) +
                                (options.SkipsUnmatchedPixels() ? "" : " unskipped");
      std::string counts;
      for (const uint16_t c : lane_counts) counts += " " + std::to_string(c);
      std::printf("%s: sample lanes per evaluation:%s (%zu pixels differ from the twin)\n", label.c_str(),
                  counts.c_str(), lanes_differ);
      std::printf("%s: %zu flat pixels of %d (%zu updated, %zu kept), evaluations flat %llu textured %llu\n",
                  label.c_str(), flat, W * H, flat_updated, flat_kept,
                  static_cast<unsigned long long>(flat_evals), static_cast<unsigned long long>(textured_evals));
      EXPECT_GT(flat, static_cast<size_t>(W * H / 16)) << label;
      EXPECT_EQ(flat_evals, 0u) << label;
      EXPECT_GT(textured_evals, 0u) << label;
      if (device.type == "cpu") EXPECT_EQ(differ, 0u) << label;
      // Integers from thresholds on float statistics: exact where kernel and twin agree bit for
      // bit (CPUs); elsewhere a window's variance within rounding of a threshold may flip.
      if (device.type == "cpu") EXPECT_EQ(lanes_differ, 0u) << label;
      EXPECT_LE(lanes_differ, static_cast<size_t>(W * H / 100)) << label;
      EXPECT_EQ(lane_counts.count(0), 1u) << label;
      EXPECT_EQ(lane_counts.count(36), 1u) << label;  // one square level: 4 chunks of 8 and 4 lanes
      if (options.cost_scales > 1) {  // flatter windows sample more than one level
        EXPECT_GT(*lane_counts.rbegin(), 40u) << label;
      }
      if (options.SkipsUnmatchedPixels()) {
        EXPECT_EQ(flat_kept, flat_updated) << label;
      } else {
        EXPECT_LT(flat_kept, flat_updated / 2) << label;
      }
    }
  }
}

// Refinement scores a candidate with WeightedCostBelow (problem.cl and its twin), which stops
// summing sources once the partial cost reaches the current cost. On random planes, view
// weights and bounds of a real problem it must decide `c < bound` exactly as the full
// WeightedCost, return the full cost bit for bit whenever that is below the bound, never score
// more sources, and stop early often enough to matter. Kernel and twin are held to the same
// bits by the step tests above (the update step runs refinement).
TEST(WeightedCostBelow, DecidesLikeTheFullCostAndStopsEarly) {
  const std::string dir = test::TempDir();
  const Workspace ws = test::SmallSyntheticWorkspace(dir, 4, 64, 48);
  for (const PatchMatchOptions& options : {test::FastOptions(), test::SdMvsOptions()}) {
    PassInputs inputs(ws, options, SegmentationOptions{});
    const PatchMatchInput in = inputs.Input(1, 0);
    const PackedProblem problem = PackProblem(in, options);
    const reference::ProblemView pb = reference::MakeProblemView(problem, options);
    ASSERT_GE(pb.num_sources, 2);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    int below = 0, stopped_early = 0, trials = 0;
    for (int t = 0; t < 3000; ++t) {
      const int x = static_cast<int>(unit(rng) * (pb.width - 1)), y = static_cast<int>(unit(rng) * (pb.height - 1));
      const float u = static_cast<float>(x) + 0.5f, v = static_cast<float>(y) + 0.5f;
      const reference::Vec3 ray = reference::PixelRay(pb.K, u, v);
      reference::Vec3 n = reference::Normalize({unit(rng) - 0.5f, unit(rng) - 0.5f, -unit(rng)});
      if (!(reference::Dot(n, ray) < 0.0f)) n = {-n.x, -n.y, -n.z};
      const float depth = pb.depth_min + unit(rng) * (pb.depth_max - pb.depth_min);
      const reference::Vec4 plane{n.x, n.y, n.z, reference::PlaneDistance(pb.K, n, u, v, depth)};
      std::vector<float> weights(pb.num_sources);
      float weight_sum = 0.0f;
      for (float& w : weights) {
        w = unit(rng) < 0.3f ? 0.0f : unit(rng);
        weight_sum += w;
      }
      if (!(weight_sum > 0.0f)) continue;
      const reference::RefPatch patch = reference::BuildRefPatch(pb, x, y);
      uint32_t full_evals = 0, below_evals = 0;
      const float full = reference::WeightedCost(pb, patch, x, y, plane, weights.data(), weight_sum, &full_evals);
      const float bound = 2.0f * unit(rng);
      const float c = reference::WeightedCostBelow(pb, patch, x, y, plane, weights.data(), weight_sum,
                                                   bound, &below_evals);
      ++trials;
      ASSERT_EQ(c < bound, full < bound) << "pixel " << x << "," << y << " bound " << bound;
      ASSERT_LE(below_evals, full_evals);
      if (full < bound) {
        ++below;
        ASSERT_EQ(c, full);
        ASSERT_EQ(below_evals, full_evals);
      }
      if (below_evals < full_evals) ++stopped_early;
    }
    std::printf("cost_scales %d: %d trials, %d below the bound, %d stopped early\n", options.cost_scales,
                trials, below, stopped_early);
    EXPECT_GT(below, trials / 10);
    EXPECT_GT(stopped_early, trials / 10);
  }
}

}  // namespace
}  // namespace sdmvs
