// EM hyperparameter optimisation (DESIGN §3.8, paper §"EM-based Hyperparameters Optimization"):
// the host-side M-step. The E-step (a PatchMatch pass with the weights fixed) yields, on the
// reliable pixels (reliable_pixels.h), the three cost terms of the current hypotheses; the
// M-step picks the weights of C_ag = w_ms C_ms + w_rp C_rp + w_pc C_pc that minimise
//   sum_p (w_ms C_ms(p) + w_rp C_rp(p) + w_pc C_pc(p))
//   s.t. w_ms + w_rp + w_pc = 1, w_ms, w_rp, w_pc >= eta,
// after normalising every term to [0, 1] over those pixels (min-max), so that no term wins by
// its scale alone. The objective is linear, so the optimum is a vertex of the feasible
// triangle: eta for every term except the one with the smallest normalised sum, which gets
// 1 - 2 eta.
#pragma once
#include <array>
#include <string>
#include <vector>

namespace sdmvs {

struct EmOptions {
  float eta = 0.1f;            // lower bound of every weight after an M-step, 0..1/3
  float w_ms = 1.0f;           // initial weight of the multi-scale NCC cost (before any M-step)
  float w_rp = 0.2f;           // initial weight of the reprojection cost
  float w_pc = 0.2f;           // initial weight of the Laplacian (photometric consistency) cost
  float sift_ratio = 0.8f;     // Lowe ratio test: best / second-best descriptor distance < this
  float max_sampson_px = 2.0f; // pixels: matches with a larger Sampson distance under the known
                               // cameras are not reliable
  int max_features = 4000;     // SIFT keypoints kept per image (strongest first)
  int min_pixels = 30;         // fewer reliable pixels => the M-step keeps the previous weights

  void Check() const;  // throws Error("EmOptions.<field> ...") for an invalid value
  void Print() const;
};

// Per reliable pixel, the three cost terms of the current hypothesis (equal lengths).
struct CostTerms {
  std::vector<float> ms, rp, pc;
};

struct EmWeights {
  float w_ms = 1.0f;
  float w_rp = 0.2f;
  float w_pc = 0.2f;
};

// The initial weights of `options`.
EmWeights InitialWeights(const EmOptions& options);

// Coefficients of the M-step objective per pixel: for each term (ms, rp, pc) the mean over the
// pixels of its min-max normalised value (a constant term normalises to 0). Pixels where any
// term is not finite are left out. The objective sum_p equals n times Coefficients . w, so
// both have the same minimiser. Throws Error when the three vectors differ in length.
std::array<double, 3> ObjectiveCoefficients(const CostTerms& terms, int* num_used = nullptr);

// Objective per pixel: coefficients . (w_ms, w_rp, w_pc).
double Objective(const std::array<double, 3>& coefficients, const EmWeights& weights);

// The M-step. With fewer than options.min_pixels usable pixels the weights stay `previous`.
// Ties between normalised sums go to ms, then rp, then pc. *log_line (when given) gets e.g.
// "w_ms=0.800 w_rp=0.100 w_pc=0.100 (n=1234 pixels)", or the same followed by
// "(kept: n=12 pixels < min_pixels 30)" when the weights were kept.
EmWeights SolveWeights(const CostTerms& terms, const EmWeights& previous,
                       const EmOptions& options, std::string* log_line);
// The same with previous = InitialWeights(options).
EmWeights SolveWeights(const CostTerms& terms, const EmOptions& options, std::string* log_line);

// Largest violation of the KKT conditions of the M-step problem at `weights`, in units of the
// per-pixel objective: primal feasibility (|sum w - 1|, eta - w_i), dual feasibility (-mu_i)
// and complementary slackness (|mu_i (w_i - eta)|), where stationarity c_i + lambda - mu_i = 0
// defines mu_i from the multiplier lambda of the equality, and lambda is chosen to make the
// largest violation smallest. ~0 exactly at the minimisers. c = ObjectiveCoefficients(terms).
double KktViolation(const CostTerms& terms, const EmWeights& weights, double eta);
double KktViolation(const std::array<double, 3>& coefficients, const EmWeights& weights,
                    double eta);

}  // namespace sdmvs
