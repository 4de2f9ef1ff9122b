// The EM M-step: closed-form vertex solution of the linear program over the bounded simplex,
// and the KKT residual used to verify it.
#include "sdmvs/mvs/em_weights.h"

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
  // eta > 1/3 leaves no feasible weights (three weights >= eta summing to 1).
  Require(std::isfinite(eta) && eta >= 0 && eta <= 1.0f / 3.0f,
          "EmOptions.eta " + Text(eta) + ": must be in [0, 1/3]");
  CheckWeight("w_ms", w_ms);
  CheckWeight("w_rp", w_rp);
  CheckWeight("w_pc", w_pc);
  Require(w_ms + w_rp + w_pc > 0, "EmOptions.w_ms/w_rp/w_pc: at least one weight must be > 0");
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

std::array<double, 3> ObjectiveCoefficients(const CostTerms& terms, int* num_used) {
  const size_t n = terms.ms.size();
  Require(terms.rp.size() == n && terms.pc.size() == n,
          "EM M-step: cost terms differ in length (ms " + Text(terms.ms.size()) + ", rp " +
              Text(terms.rp.size()) + ", pc " + Text(terms.pc.size()) + ")");
  const std::vector<float>* columns[3] = {&terms.ms, &terms.rp, &terms.pc};
  std::vector<char> usable(n, 1);
  for (size_t p = 0; p < n; ++p) {
    for (const auto* column : columns) usable[p] &= std::isfinite((*column)[p]) ? 1 : 0;
  }
  const int used = static_cast<int>(std::count(usable.begin(), usable.end(), 1));
  if (num_used) *num_used = used;
  std::array<double, 3> coefficients = {0, 0, 0};
  if (used == 0) return coefficients;
  for (int k = 0; k < 3; ++k) {
    const std::vector<float>& column = *columns[k];
    double low = std::numeric_limits<double>::infinity();
    double high = -low;
    for (size_t p = 0; p < n; ++p) {
      if (!usable[p]) continue;
      low = std::min(low, static_cast<double>(column[p]));
      high = std::max(high, static_cast<double>(column[p]));
    }
    const double range = high - low;
    if (!(range > 0)) continue;  // constant term: normalises to 0 everywhere
    double sum = 0;
    for (size_t p = 0; p < n; ++p) {
      if (usable[p]) sum += (column[p] - low) / range;
    }
    coefficients[k] = sum / used;
  }
  return coefficients;
}

double Objective(const std::array<double, 3>& c, const EmWeights& w) {
  return c[0] * w.w_ms + c[1] * w.w_rp + c[2] * w.w_pc;
}

EmWeights SolveWeights(const CostTerms& terms, const EmWeights& previous,
                       const EmOptions& options, std::string* log_line) {
  options.Check();
  int used = 0;
  const std::array<double, 3> c = ObjectiveCoefficients(terms, &used);
  if (used < options.min_pixels) {
    if (log_line) {
      *log_line = WeightsText(previous) + " (kept: n=" + Text(used) + " pixels < min_pixels " +
                  Text(options.min_pixels) + ")";
    }
    return previous;
  }
  // Strict '<' keeps the first of equal coefficients: ties go to ms, then rp, then pc.
  int best = 0;
  for (int k = 1; k < 3; ++k) {
    if (c[k] < c[best]) best = k;
  }
  float w[3] = {options.eta, options.eta, options.eta};
  w[best] = 1.0f - 2.0f * options.eta;
  const EmWeights result{w[0], w[1], w[2]};
  if (log_line) *log_line = WeightsText(result) + " (n=" + Text(used) + " pixels)";
  return result;
}

EmWeights SolveWeights(const CostTerms& terms, const EmOptions& options, std::string* log_line) {
  return SolveWeights(terms, InitialWeights(options), options, log_line);
}

double KktViolation(const std::array<double, 3>& c, const EmWeights& weights, double eta) {
  const double w[3] = {weights.w_ms, weights.w_rp, weights.w_pc};
  double primal = std::abs(w[0] + w[1] + w[2] - 1.0);
  for (double wi : w) primal = std::max(primal, eta - wi);
  // With mu_i = c_i + lambda (stationarity), every other residual is the maximum of lines in
  // lambda: -(c_i + lambda) (dual feasibility) and +-(w_i - eta)(c_i + lambda) (slackness), and
  // 0. That maximum is convex and piecewise linear, so its minimum over lambda lies where two
  // of the lines cross (or where a line crosses 0): evaluate it at all those lambdas.
  struct Line { double slope, offset; };  // slope * lambda + offset
  std::vector<Line> lines = {{0, 0}};
  for (int i = 0; i < 3; ++i) {
    lines.push_back({-1, -c[i]});
    const double s = w[i] - eta;
    lines.push_back({s, s * c[i]});
    lines.push_back({-s, -s * c[i]});
  }
  auto residual = [&](double lambda) {
    double worst = 0;
    for (const Line& line : lines) worst = std::max(worst, line.slope * lambda + line.offset);
    return worst;
  };
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) best = std::min(best, residual(-c[i]));
  for (size_t a = 0; a < lines.size(); ++a) {
    for (size_t b = a + 1; b < lines.size(); ++b) {
      const double ds = lines[a].slope - lines[b].slope;
      if (ds == 0) continue;
      best = std::min(best, residual((lines[b].offset - lines[a].offset) / ds));
    }
  }
  return std::max(primal, best);
}

double KktViolation(const CostTerms& terms, const EmWeights& weights, double eta) {
  return KktViolation(ObjectiveCoefficients(terms), weights, eta);
}

}  // namespace sdmvs
