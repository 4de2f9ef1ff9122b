// The EM M-step: the closed-form vertex against a brute-force search of the feasible segment,
// the KKT conditions at and away from it, unit invariance of the reliable/view ratios, the
// temple's near-zero Laplacian term not winning, deterministic ties, and the fallback when too
// few reliable pixels exist.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "sdmvs/core/error.h"
#include "sdmvs/mvs/em/em_weights.h"

namespace sdmvs {
namespace {

// n pixels; term k uniform in [0, scale_k] raised to power_k (power > 1 pushes mass towards 0,
// i.e. a smaller mean), so the reliable/view ratio is controlled by the powers when the view
// set is drawn with power 1.
CostTerms RandomTerms(int n, uint32_t seed, std::array<double, 3> power,
                      std::array<double, 3> scale = {2, 3, 2}) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  CostTerms terms;
  std::vector<float>* columns[3] = {&terms.ms, &terms.rp, &terms.pc};
  for (int p = 0; p < n; ++p) {
    for (int k = 0; k < 3; ++k) {
      columns[k]->push_back(static_cast<float>(scale[k] * std::pow(u(rng), power[k])));
    }
  }
  return terms;
}

CostTerms UniformView(uint32_t seed, std::array<double, 3> scale = {2, 3, 2}) {
  return RandomTerms(4000, seed, {1, 1, 1}, scale);
}

// Every point of the feasible segment: w_ms fixed, w_rp + w_pc = budget, both >= eta.
std::vector<EmWeights> FeasibleSegment(const EmOptions& o, int steps) {
  std::vector<EmWeights> points;
  const double free = o.Budget() - 2 * o.eta;
  for (int i = 0; i <= steps; ++i) {
    const double a = double(i) / steps;
    points.push_back({o.w_ms, float(o.eta + free * a), float(o.eta + free * (1 - a))});
  }
  return points;
}

TEST(EmWeights, ClosedFormBeatsEveryPointOfTheFeasibleSegment) {
  EmOptions options;
  const std::array<std::array<double, 3>, 3> powers = {{{3, 3, 1}, {1, 1, 3}, {1.2, 1.1, 1.3}}};
  const int expected_winner[] = {1, 2, 2};  // ratio of u^p to u: 2 / (p + 1)
  for (size_t trial = 0; trial < powers.size(); ++trial) {
    const CostTerms reliable = RandomTerms(500, 7 + trial, powers[trial]);
    const CostTerms view = UniformView(100 + trial);
    const EmWeights w = SolveWeights(reliable, view, options, nullptr);
    EXPECT_FLOAT_EQ(w.w_ms, options.w_ms) << "the M-step keeps the NCC weight";
    EXPECT_NEAR(w.w_rp + w.w_pc, options.Budget(), 1e-6);
    const std::array<double, 3> c = ObjectiveCoefficients(reliable, view);
    const double best = Objective(c, w);
    double segment_min = std::numeric_limits<double>::infinity();
    for (const EmWeights& g : FeasibleSegment(options, 400)) {
      segment_min = std::min(segment_min, Objective(c, g));
      EXPECT_LE(best, Objective(c, g) + 1e-6) << "trial " << trial << " w_rp=" << g.w_rp;
    }
    // The segment contains its end points, so its minimum is the closed form's value.
    EXPECT_NEAR(best, segment_min, 1e-6);
    const float winner = expected_winner[trial] == 1 ? w.w_rp : w.w_pc;
    EXPECT_FLOAT_EQ(winner, options.Budget() - options.eta) << "trial " << trial;
  }
}

TEST(EmWeights, KktHoldsAtTheSolutionAndFailsElsewhere) {
  EmOptions options;
  const CostTerms reliable = RandomTerms(800, 3, {1, 2.5, 1.5});
  const CostTerms view = UniformView(4);
  const EmWeights w = SolveWeights(reliable, view, options, nullptr);
  EXPECT_FLOAT_EQ(w.w_rp, 0.3f);
  EXPECT_FLOAT_EQ(w.w_pc, 0.1f);
  const std::array<double, 3> c = ObjectiveCoefficients(reliable, view);
  EXPECT_LT(KktViolation(c, w, options), 1e-6);
  ASSERT_GT(c[2] - c[1], 0.05);  // the terms differ clearly, so other points are clearly not optimal
  // Feasible but not optimal: the other end point and interior points.
  const EmWeights others[] = {{1.0f, 0.1f, 0.3f}, {1.0f, 0.2f, 0.2f}, {1.0f, 0.25f, 0.15f}};
  for (const EmWeights& o : others) {
    EXPECT_GT(KktViolation(c, o, options), 0.002) << o.w_rp << " " << o.w_pc;
  }
  // Infeasible points violate primal feasibility by the amount they are off.
  EXPECT_NEAR(KktViolation(c, EmWeights{1.0f, 0.35f, 0.1f}, options), 0.05, 1e-6);
  EXPECT_NEAR(KktViolation(c, EmWeights{1.0f, 0.35f, 0.05f}, options), 0.05, 1e-6);
  EXPECT_NEAR(KktViolation(c, EmWeights{0.1f, 0.3f, 0.1f}, options), 0.9, 1e-6);
}

TEST(EmWeights, KktAgreesWithTheOptimumOnRandomCoefficients) {
  // Independent of SolveWeights: for random coefficients, an end point of the segment
  // satisfies KKT iff its objective is the smaller of the two.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 3);
  const EmOptions options;
  for (int trial = 0; trial < 200; ++trial) {
    const std::array<double, 3> c = {u(rng), u(rng), u(rng)};
    const EmWeights ends[2] = {{1.0f, 0.3f, 0.1f}, {1.0f, 0.1f, 0.3f}};
    const double values[2] = {Objective(c, ends[0]), Objective(c, ends[1])};
    const double best = std::min(values[0], values[1]);
    for (int k = 0; k < 2; ++k) {
      const double kkt = KktViolation(c, ends[k], options);
      if (values[k] == best) {
        EXPECT_LT(kkt, 1e-6);
      } else if (values[k] - best > 1e-3) {
        EXPECT_GT(kkt, 1e-5);
      }
    }
  }
}

TEST(EmWeights, CoefficientsAreFreeOfEachTermsUnit) {
  EmOptions options;
  CostTerms reliable = RandomTerms(300, 5, {1, 1.3, 3}, {1, 1, 1});
  CostTerms view = UniformView(6, {1, 1, 1});
  const std::array<double, 3> c = ObjectiveCoefficients(reliable, view);
  const EmWeights before = SolveWeights(reliable, view, options, nullptr);
  EXPECT_FLOAT_EQ(before.w_pc, 0.3f);
  // pc in other units (x 1000) in both sets: the same coefficients and the same answer.
  for (float& v : reliable.pc) v *= 1000;
  for (float& v : view.pc) v *= 1000;
  const std::array<double, 3> scaled = ObjectiveCoefficients(reliable, view);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(scaled[k], c[k], 1e-9 * std::abs(c[k]) + 1e-12);
  const EmWeights after = SolveWeights(reliable, view, options, nullptr);
  EXPECT_FLOAT_EQ(after.w_rp, before.w_rp);
  EXPECT_FLOAT_EQ(after.w_pc, before.w_pc);
}

TEST(EmWeights, ATermThatIsSmallEverywhereDoesNotWin) {
  // The temple case: the Laplacian difference is ~0 on a black background, so its values are
  // small, but larger on the reliable (textured) pixels than on the average pixel; the
  // reprojection error is larger in absolute terms but much smaller where the depth is right.
  CostTerms view, reliable;
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(0, 1);
  for (int p = 0; p < 3000; ++p) {
    const bool background = p % 4 != 0;
    view.ms.push_back(background ? 1.5f + 0.5f * u(rng) : 0.4f * u(rng));
    view.rp.push_back(background ? 3.0f * u(rng) : 1.0f * u(rng));
    view.pc.push_back(background ? 0.002f * u(rng) : 0.1f * u(rng));
  }
  for (int p = 0; p < 100; ++p) {
    reliable.ms.push_back(0.4f * u(rng));
    reliable.rp.push_back(1.0f * u(rng));
    reliable.pc.push_back(0.1f * u(rng));
  }
  const EmOptions options;
  const std::array<double, 3> c = ObjectiveCoefficients(reliable, view);
  EXPECT_GT(c[2], 1.5);  // pc is larger on the reliable pixels than on the average pixel
  EXPECT_LT(c[1], 0.5);
  const EmWeights w = SolveWeights(reliable, view, options, nullptr);
  EXPECT_FLOAT_EQ(w.w_ms, 1.0f);
  EXPECT_FLOAT_EQ(w.w_rp, 0.3f);
  EXPECT_FLOAT_EQ(w.w_pc, 0.1f);
}

TEST(EmWeights, TiesGoToRpAndAZeroTermCarriesNoInformation) {
  EmOptions options;
  CostTerms reliable = RandomTerms(100, 9, {2, 2, 2}, {1, 1, 1});
  CostTerms view = UniformView(10, {1, 1, 1});
  reliable.pc = reliable.rp;
  view.pc = view.rp;
  EXPECT_FLOAT_EQ(SolveWeights(reliable, view, options, nullptr).w_rp, 0.3f);
  // A term that is 0 on every pixel has coefficient 1 (no information): the other wins.
  std::fill(view.rp.begin(), view.rp.end(), 0.0f);
  std::fill(reliable.rp.begin(), reliable.rp.end(), 0.0f);
  const std::array<double, 3> c = ObjectiveCoefficients(reliable, view);
  EXPECT_EQ(c[1], 1.0);
  EXPECT_LT(c[2], 1.0);
  EXPECT_FLOAT_EQ(SolveWeights(reliable, view, options, nullptr).w_pc, 0.3f);
}

TEST(EmWeights, TooFewPixelsKeepThePreviousWeights) {
  EmOptions options;
  const CostTerms view = UniformView(1);
  const CostTerms few = RandomTerms(options.min_pixels - 1, 2, {1, 1, 3});
  std::string log;
  const EmWeights previous{1.0f, 0.1f, 0.3f};
  EmWeights w = SolveWeights(few, view, previous, options, &log);
  EXPECT_FLOAT_EQ(w.w_rp, 0.1f);
  EXPECT_FLOAT_EQ(w.w_pc, 0.3f);
  EXPECT_EQ(log, "w_ms=1.000 w_rp=0.100 w_pc=0.300 (kept: n=29 pixels < min_pixels 30)");
  // Without explicit previous weights: the initial (1, 0.2, 0.2).
  w = SolveWeights(few, view, options, &log);
  EXPECT_FLOAT_EQ(w.w_ms, 1.0f);
  EXPECT_FLOAT_EQ(w.w_rp, 0.2f);
  EXPECT_FLOAT_EQ(w.w_pc, 0.2f);

  // Enough pixels: solved (rp wins) and logged with the ratios.
  CostTerms enough = RandomTerms(options.min_pixels, 2, {1, 3, 1});
  w = SolveWeights(enough, view, previous, options, &log);
  EXPECT_FLOAT_EQ(w.w_rp, 0.3f);
  EXPECT_EQ(log.rfind("w_ms=1.000 w_rp=0.300 w_pc=0.100 (n=30 pixels; reliable/view mean ms ", 0), 0u)
      << log;
  // A non-finite term removes its pixel from the count.
  enough.rp[4] = std::numeric_limits<float>::quiet_NaN();
  w = SolveWeights(enough, view, previous, options, &log);
  EXPECT_FLOAT_EQ(w.w_rp, 0.1f) << "29 usable pixels: kept";
  EXPECT_NE(log.find("n=29"), std::string::npos) << log;
}

TEST(EmWeights, BadInputIsAnError) {
  EmOptions options;
  CostTerms terms{{1, 2}, {1}, {1, 2}};
  const CostTerms view = UniformView(3);
  EXPECT_THROW(SolveWeights(terms, view, options, nullptr), Error);
  EXPECT_THROW(SolveWeights(view, terms, options, nullptr), Error);
  options.eta = 0.21f;  // > (0.2 + 0.2) / 2: no feasible weights
  try {
    options.Check();
    FAIL() << "eta 0.21 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("EmOptions.eta"), std::string::npos) << e.what();
  }
  options = EmOptions();
  options.sift_ratio = 1.5f;
  EXPECT_THROW(options.Check(), Error);
  options = EmOptions();
  options.w_rp = -1;
  EXPECT_THROW(options.Check(), Error);
  options = EmOptions();
  options.min_pixels = 0;
  EXPECT_THROW(options.Check(), Error);
  EXPECT_NO_THROW(EmOptions().Check());
}

}  // namespace
}  // namespace sdmvs
