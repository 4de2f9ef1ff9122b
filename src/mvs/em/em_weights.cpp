// The EM M-step: closed-form vertex solution of the linear program over the auxiliary-weight
// budget (em_weights.h says why it is not the paper's simplex), and the KKT residual used to
// verify it.
#include "sdmvs/mvs/em/em_weights.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <sstream>

#include "sdmvs/core/error.h"

namespace sdmvs {
namespace {

template <typename T>
std::string Text(T value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

void CheckWeight(const char* field, float value) {
  Require(std::isfinite(value) && value >= 0,
          std::string("EmOptions.") + field + " " + Text(value) + ": must be a finite weight >= 0");
}

std::string WeightsText(const EmWeights& w) {
  char text[96];
  std::snprintf(text, sizeof(text), "w_ms=%.3f w_rp=%.3f w_pc=%.3f", w.w_ms, w.w_rp, w.w_pc);
  return text;
}

}  // namespace

void EmOptions::Check() const {
  CheckWeight("w_ms", w_ms);
  CheckWeight("w_rp", w_rp);
  CheckWeight("w_pc", w_pc);
  Require(w_ms > 0, "EmOptions.w_ms " + Text(w_ms) + ": must be > 0 (the M-step keeps it)");
  // eta > budget / 2 leaves no feasible weights (w_rp, w_pc >= eta summing to the budget).
  Require(std::isfinite(eta) && eta >= 0 && eta <= 0.5f * Budget(),
          "EmOptions.eta " + Text(eta) + ": must be in [0, (w_rp + w_pc) / 2 = " +
              Text(0.5f * Budget()) + "]");
  Require(std::isfinite(sift_ratio) && sift_ratio > 0 && sift_ratio <= 1,
          "EmOptions.sift_ratio " + Text(sift_ratio) + ": must be in (0, 1]");
  Require(std::isfinite(max_sampson_px) && max_sampson_px > 0,
          "EmOptions.max_sampson_px " + Text(max_sampson_px) + ": must be a positive number of pixels");
  Require(max_features >= 1 && max_features <= 1000000,
          "EmOptions.max_features " + Text(max_features) + ": must be in 1..1000000");
  Require(min_pixels >= 1, "EmOptions.min_pixels " + Text(min_pixels) + ": must be >= 1");
}

void EmOptions::Print() const {
  std::cout << "[EM]\n"
            << "  eta = " << eta << "\n"
            << "  w_ms = " << w_ms << "\n"
            << "  w_rp = " << w_rp << "\n"
            << "  w_pc = " << w_pc << "\n"
            << "  sift_ratio = " << sift_ratio << "\n"
            << "  max_sampson_px = " << max_sampson_px << "\n"
            << "  max_features = " << max_features << "\n"
            << "  min_pixels = " << min_pixels << "\n";
}

EmWeights InitialWeights(const EmOptions& options) {
  return EmWeights{options.w_ms, options.w_rp, options.w_pc};
}

namespace {

// Sums of the three terms over the pixels whose terms are all finite; returns their number.
size_t UsableSums(const CostTerms& terms, const char* which, std::array<double, 3>* sums) {
  const size_t n = terms.ms.size();
  Require(terms.rp.size() == n && terms.pc.size() == n,
          std::string("EM M-step: the ") + which + " cost terms differ in length (ms " +
              Text(terms.ms.size()) + ", rp " + Text(terms.rp.size()) + ", pc " +
              Text(terms.pc.size()) + ")");
  *sums = {0, 0, 0};
  size_t used = 0;
  for (size_t p = 0; p < n; ++p) {
    const float v[3] = {terms.ms[p], terms.rp[p], terms.pc[p]};
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) continue;
    for (int k = 0; k < 3; ++k) (*sums)[k] += v[k];
    ++used;
  }
  return used;
}

}  // namespace

std::array<double, 3> ObjectiveCoefficients(const CostTerms& reliable, const CostTerms& view,
                                            int* num_used) {
  std::array<double, 3> reliable_sum, view_sum;
  const size_t n_reliable = UsableSums(reliable, "reliable-pixel", &reliable_sum);
  const size_t n_view = UsableSums(view, "view", &view_sum);
  if (num_used) *num_used = static_cast<int>(n_reliable);
  std::array<double, 3> c = {1, 1, 1};
  if (n_reliable == 0 || n_view == 0) return c;
  for (int k = 0; k < 3; ++k) {
    const double view_mean = view_sum[k] / n_view;
    if (view_mean > 0) c[k] = (reliable_sum[k] / n_reliable) / view_mean;
  }
  return c;
}

double Objective(const std::array<double, 3>& c, const EmWeights& w) {
  return c[0] * w.w_ms + c[1] * w.w_rp + c[2] * w.w_pc;
}

EmWeights SolveWeights(const CostTerms& reliable, const CostTerms& view,
                       const EmWeights& previous, const EmOptions& options,
                       std::string* log_line) {
  options.Check();
  int used = 0;
  const std::array<double, 3> c = ObjectiveCoefficients(reliable, view, &used);
  if (used < options.min_pixels) {
    if (log_line) {
      *log_line = WeightsText(previous) + " (kept: n=" + Text(used) + " pixels < min_pixels " +
                  Text(options.min_pixels) + ")";
    }
    return previous;
  }
  // The vertex of the budget segment with the smaller objective; '<=' gives ties to rp.
  const float budget = options.Budget();
  EmWeights result{options.w_ms, options.eta, options.eta};
  if (c[1] <= c[2]) {
    result.w_rp = budget - options.eta;
  } else {
    result.w_pc = budget - options.eta;
  }
  if (log_line) {
    char ratios[96];
    std::snprintf(ratios, sizeof(ratios), "; reliable/view mean ms %.2f rp %.2f pc %.2f", c[0],
                  c[1], c[2]);
    *log_line = WeightsText(result) + " (n=" + Text(used) + " pixels" + ratios + ")";
  }
  return result;
}

EmWeights SolveWeights(const CostTerms& reliable, const CostTerms& view,
                       const EmOptions& options, std::string* log_line) {
  return SolveWeights(reliable, view, InitialWeights(options), options, log_line);
}

double KktViolation(const std::array<double, 3>& c, const EmWeights& weights,
                    const EmOptions& options) {
  const double eta = options.eta;
  const double w[2] = {weights.w_rp, weights.w_pc};
  const double cost[2] = {c[1], c[2]};
  double primal = std::max(std::abs(weights.w_ms - static_cast<double>(options.w_ms)),
                           std::abs(w[0] + w[1] - static_cast<double>(options.Budget())));
  for (double wi : w) primal = std::max(primal, eta - wi);
  // With mu_i = c_i + lambda (stationarity), every other residual is the maximum of lines in
  // lambda: -(c_i + lambda) (dual feasibility) and +-(w_i - eta)(c_i + lambda) (slackness), and
  // 0. That maximum is convex and piecewise linear, so its minimum over lambda lies where two
  // of the lines cross (or where a line crosses 0): evaluate it at all those lambdas.
  struct Line { double slope, offset; };  // slope * lambda + offset
  std::vector<Line> lines = {{0, 0}};
  for (int i = 0; i < 2; ++i) {
    lines.push_back({-1, -cost[i]});
    const double s = w[i] - eta;
    lines.push_back({s, s * cost[i]});
    lines.push_back({-s, -s * cost[i]});
  }
  auto residual = [&](double lambda) {
    double worst = 0;
    for (const Line& line : lines) worst = std::max(worst, line.slope * lambda + line.offset);
    return worst;
  };
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 2; ++i) best = std::min(best, residual(-cost[i]));
  for (size_t a = 0; a < lines.size(); ++a) {
    for (size_t b = a + 1; b < lines.size(); ++b) {
      const double ds = lines[a].slope - lines[b].slope;
      if (ds == 0) continue;
      best = std::min(best, residual((lines[b].offset - lines[a].offset) / ds));
    }
  }
  return std::max(primal, best);
}

}  // namespace sdmvs
