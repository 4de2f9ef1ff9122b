// The EM M-step: the closed-form vertex against a brute-force search of the feasible triangle,
// the KKT conditions at and away from it, scale invariance from the min-max normalisation,
// deterministic ties, and the fallback when too few reliable pixels exist.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "sdmvs/core/error.h"
#include "sdmvs/mvs/em_weights.h"

namespace sdmvs {
namespace {

// n pixels; term k uniform in [0, scale_k] raised to power_k (power > 1 pushes mass towards 0,
// i.e. a smaller normalised mean), so the winner is controlled by the powers.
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

int ArgMax(const EmWeights& w) {
  return w.w_ms >= w.w_rp && w.w_ms >= w.w_pc ? 0 : (w.w_rp >= w.w_pc ? 1 : 2);
}

TEST(EmWeights, ClosedFormBeatsEveryPointOfAFineGridOfTheFeasibleTriangle) {
  EmOptions options;
  const std::array<std::array<double, 3>, 4> powers = {
      {{3, 1, 1}, {1, 3, 1}, {1, 1, 3}, {1.2, 1.1, 1.3}}};
  for (size_t trial = 0; trial < powers.size(); ++trial) {
    const CostTerms terms = RandomTerms(500, 7 + trial, powers[trial]);
    const EmWeights w = SolveWeights(terms, options, nullptr);
    EXPECT_NEAR(w.w_ms + w.w_rp + w.w_pc, 1.0, 1e-6);
    const std::array<double, 3> c = ObjectiveCoefficients(terms);
    const double best = Objective(c, w);
    // Feasible set: w = eta + (1 - 3 eta) * (a, b, 1 - a - b), a, b >= 0, a + b <= 1.
    const double eta = options.eta;
    const int steps = 400;
    double grid_min = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= steps; ++i) {
      for (int j = 0; i + j <= steps; ++j) {
        const double a = double(i) / steps, b = double(j) / steps;
        const EmWeights g{float(eta + (1 - 3 * eta) * a), float(eta + (1 - 3 * eta) * b),
                          float(eta + (1 - 3 * eta) * (1 - a - b))};
        grid_min = std::min(grid_min, Objective(c, g));
        EXPECT_LE(best, Objective(c, g) + 1e-6) << "trial " << trial << " a=" << a << " b=" << b;
      }
    }
    // The grid contains the vertices, so its minimum is the closed form's value.
    EXPECT_NEAR(best, grid_min, 1e-6);
    if (trial < 3) EXPECT_EQ(ArgMax(w), static_cast<int>(trial)) << "trial " << trial;
  }
}

TEST(EmWeights, KktHoldsAtTheSolutionAndFailsElsewhere) {
  EmOptions options;
  const CostTerms terms = RandomTerms(800, 3, {1, 2.5, 1.5});
  const EmWeights w = SolveWeights(terms, options, nullptr);
  EXPECT_FLOAT_EQ(w.w_rp, 0.8f);
  EXPECT_LT(KktViolation(terms, w, options.eta), 1e-6);

  const std::array<double, 3> c = ObjectiveCoefficients(terms);
  const double gap = std::min(std::abs(c[0] - c[1]), std::abs(c[2] - c[1]));
  ASSERT_GT(gap, 0.05);  // the terms differ clearly, so other points are clearly not optimal
  // Feasible but not optimal: the other vertices, an interior point, an edge point.
  const EmWeights others[] = {{0.8f, 0.1f, 0.1f}, {0.1f, 0.1f, 0.8f}, {0.4f, 0.3f, 0.3f},
                              {0.1f, 0.6f, 0.3f}};
  for (const EmWeights& o : others) {
    EXPECT_GT(KktViolation(terms, o, options.eta), 0.01)
        << o.w_ms << " " << o.w_rp << " " << o.w_pc;
  }
  // Infeasible points violate primal feasibility.
  EXPECT_NEAR(KktViolation(c, EmWeights{0.9f, 0.1f, 0.1f}, 0.1), 0.1, 1e-6);
  EXPECT_NEAR(KktViolation(c, EmWeights{0.05f, 0.85f, 0.1f}, 0.1), 0.05, 1e-6);
}

TEST(EmWeights, KktAgreesWithTheOptimumOnRandomCoefficients) {
  // Independent of SolveWeights: for random coefficients, a vertex satisfies KKT iff its
  // objective is the smallest of the three vertices'.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  const double eta = 0.1;
  for (int trial = 0; trial < 200; ++trial) {
    const std::array<double, 3> c = {u(rng), u(rng), u(rng)};
    double values[3];
    for (int k = 0; k < 3; ++k) {
      float w[3] = {0.1f, 0.1f, 0.1f};
      w[k] = 0.8f;
      values[k] = Objective(c, EmWeights{w[0], w[1], w[2]});
    }
    const double best = std::min({values[0], values[1], values[2]});
    for (int k = 0; k < 3; ++k) {
      float w[3] = {0.1f, 0.1f, 0.1f};
      w[k] = 0.8f;
      const double kkt = KktViolation(c, EmWeights{w[0], w[1], w[2]}, eta);
      if (values[k] == best) {
        EXPECT_LT(kkt, 1e-6);
      } else if (values[k] - best > 1e-3) {
        EXPECT_GT(kkt, 1e-5);
      }
    }
  }
}

TEST(EmWeights, NormalisationMakesTheAnswerScaleInvariant) {
  EmOptions options;
  // pc has the smallest normalised mean but, raw and scaled by 1000, by far the largest sum:
  // without the normalisation the weights would change.
  CostTerms terms = RandomTerms(300, 5, {1, 1.3, 3}, {1, 1, 1});
  const EmWeights before = SolveWeights(terms, options, nullptr);
  EXPECT_FLOAT_EQ(before.w_pc, 0.8f);
  for (float& v : terms.pc) v = 1000 * v + 7;
  const EmWeights after = SolveWeights(terms, options, nullptr);
  EXPECT_FLOAT_EQ(after.w_ms, before.w_ms);
  EXPECT_FLOAT_EQ(after.w_rp, before.w_rp);
  EXPECT_FLOAT_EQ(after.w_pc, before.w_pc);
  for (float& v : terms.ms) v *= 0.001f;
  const EmWeights again = SolveWeights(terms, options, nullptr);
  EXPECT_FLOAT_EQ(again.w_pc, 0.8f);
}

TEST(EmWeights, TiesAreBrokenInTheOrderMsRpPc) {
  EmOptions options;
  CostTerms terms = RandomTerms(100, 9, {2, 2, 2});
  terms.rp = terms.ms;
  terms.pc = terms.ms;
  EXPECT_FLOAT_EQ(SolveWeights(terms, options, nullptr).w_ms, 0.8f);
  // rp and pc equal, both below ms.
  for (float& v : terms.ms) v = 2 - v;  // reversed: a larger normalised mean unless symmetric
  const std::array<double, 3> c = ObjectiveCoefficients(terms);
  ASSERT_GT(c[0], c[1]);
  ASSERT_EQ(c[1], c[2]);
  EXPECT_FLOAT_EQ(SolveWeights(terms, options, nullptr).w_rp, 0.8f);
  // Every term constant => all normalise to 0 => a three-way tie, won by ms.
  CostTerms flat{std::vector<float>(50, 1.5f), std::vector<float>(50, 3.0f),
                 std::vector<float>(50, 0.0f)};
  const EmWeights w = SolveWeights(flat, options, nullptr);
  EXPECT_FLOAT_EQ(w.w_ms, 0.8f);
  EXPECT_FLOAT_EQ(w.w_rp, 0.1f);
  EXPECT_FLOAT_EQ(w.w_pc, 0.1f);
}

TEST(EmWeights, TooFewPixelsKeepThePreviousWeights) {
  EmOptions options;
  const CostTerms few = RandomTerms(options.min_pixels - 1, 2, {3, 1, 1});
  std::string log;
  const EmWeights previous{0.1f, 0.1f, 0.8f};
  EmWeights w = SolveWeights(few, previous, options, &log);
  EXPECT_FLOAT_EQ(w.w_ms, 0.1f);
  EXPECT_FLOAT_EQ(w.w_pc, 0.8f);
  EXPECT_EQ(log, "w_ms=0.100 w_rp=0.100 w_pc=0.800 (kept: n=29 pixels < min_pixels 30)");
  // Without explicit previous weights: the initial (1, 0.2, 0.2).
  w = SolveWeights(few, options, &log);
  EXPECT_FLOAT_EQ(w.w_ms, 1.0f);
  EXPECT_FLOAT_EQ(w.w_rp, 0.2f);
  EXPECT_FLOAT_EQ(w.w_pc, 0.2f);

  // Enough pixels: solved (ms wins) and logged.
  CostTerms enough = RandomTerms(options.min_pixels, 2, {3, 1, 1});
  w = SolveWeights(enough, previous, options, &log);
  EXPECT_FLOAT_EQ(w.w_ms, 0.8f);
  EXPECT_EQ(log, "w_ms=0.800 w_rp=0.100 w_pc=0.100 (n=30 pixels)");
  // A non-finite term removes its pixel from the count.
  enough.rp[4] = std::numeric_limits<float>::quiet_NaN();
  w = SolveWeights(enough, previous, options, &log);
  EXPECT_FLOAT_EQ(w.w_pc, 0.8f);
  EXPECT_NE(log.find("n=29"), std::string::npos) << log;
}

TEST(EmWeights, BadInputIsAnError) {
  EmOptions options;
  CostTerms terms{{1, 2}, {1}, {1, 2}};
  EXPECT_THROW(SolveWeights(terms, options, nullptr), Error);
  options.eta = 0.4f;
  try {
    options.Check();
    FAIL() << "eta 0.4 accepted";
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
