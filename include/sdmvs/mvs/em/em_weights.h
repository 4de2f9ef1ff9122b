// EM hyperparameter optimisation (DESIGN §3.8, paper §"EM-based Hyperparameters Optimization"):
// the host-side M-step. The E-step (a PatchMatch pass with the weights fixed) yields the three
// cost terms of every pixel's current hypothesis; the M-step chooses the weights of
//   C_ag = w_ms C_ms + w_rp C_rp + w_pc C_pc
// that minimise the aggregated cost of the reliable pixels (reliable_pixels.h, SIFT matches
// verified by the cameras):
//   min  c_rp w_rp + c_pc w_pc
//   s.t. w_rp + w_pc = w_rp0 + w_pc0 (the initial budget),  w_rp, w_pc >= eta,  w_ms = w_ms0,
// where c_k = (mean of C_k over the reliable pixels) / (mean of C_k over all pixels of the
// view): how much cheaper the term is where the depth is known to be right than where it is
// anything. c_k = 1 means the term does not tell right from wrong; a term's unit cancels.
// The objective is linear, so the optimum is a vertex: eta for one auxiliary term, the rest of
// the budget for the other.
//
// Two deviations from the paper's M-step (min over w_ms + w_rp + w_pc = 1, all >= eta, with
// every term min-max normalised over the reliable pixels), both measured on the temple
// (16 views at 320 px):
// - min-max normalisation rewards a term that is small everywhere: the Laplacian difference
//   C_pc on the temple's black background is ~0 for any depth, so its normalised mean was the
//   smallest and every M-step chose w_pc = 0.8 although C_pc is 2.2-2.9x *larger* on the
//   reliable pixels than on the average pixel. The ratio to the view mean ranks it last.
// - with the NCC weight free to fall to eta, the aggregated cost of a pixel shrinks ~10x and
//   the NCC-calibrated thresholds downstream (--PatchMatch.max_output_cost 1.2, the planar
//   prior's 0.8) accept almost anything: on temple view 4, whose black background is 73 % of
//   the image, 38 % of the background had a depth after the photometric pass and 100 % after
//   the geometric passes (27 % with this M-step, 30 % without EM). The NCC cost is the
//   evidence the other two terms regularise, so the M-step keeps w_ms and redistributes the
//   auxiliary weights within their initial budget.
#pragma once
#include <array>
#include <string>
#include <vector>

namespace sdmvs {

struct EmOptions {
  float eta = 0.1f;            // lower bound of w_rp and w_pc after an M-step, 0..(w_rp + w_pc)/2
  float w_ms = 1.0f;           // weight of the multi-scale NCC cost (kept by every M-step)
  float w_rp = 0.2f;           // initial weight of the reprojection cost
  float w_pc = 0.2f;           // initial weight of the Laplacian (photometric consistency) cost
  float sift_ratio = 0.8f;     // Lowe ratio test: best / second-best descriptor distance < this
  float max_sampson_px = 2.0f; // pixels: matches with a larger Sampson distance under the known
                               // cameras are not reliable
  int max_features = 4000;     // SIFT keypoints kept per image (strongest first)
  int min_pixels = 30;         // fewer reliable pixels => the M-step keeps the previous weights

  // w_rp + w_pc: what the M-step distributes between the two auxiliary terms.
  float Budget() const { return w_rp + w_pc; }
  void Check() const;  // throws Error("EmOptions.<field> ...") for an invalid value
  void Print() const;
};

// Per pixel, the three cost terms of its current hypothesis (equal lengths).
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

// Coefficients c_ms, c_rp, c_pc of the M-step objective: each term's mean over the usable
// `reliable` pixels divided by its mean over the usable `view` pixels (1 when that mean is not
// > 0: a term that is 0 everywhere carries no information). A pixel is usable when its three
// terms are finite; *num_used gets the number of usable reliable pixels. Multiplying a term by
// a positive constant in both sets leaves the coefficients unchanged. Throws Error when the
// three vectors of a set differ in length.
std::array<double, 3> ObjectiveCoefficients(const CostTerms& reliable, const CostTerms& view,
                                            int* num_used = nullptr);

// Objective per pixel: coefficients . (w_ms, w_rp, w_pc).
double Objective(const std::array<double, 3>& coefficients, const EmWeights& weights);

// The M-step. With fewer than options.min_pixels usable reliable pixels the weights stay
// `previous`. Ties go to rp. *log_line (when given) gets e.g.
// "w_ms=1.000 w_rp=0.300 w_pc=0.100 (n=130 pixels; reliable/view mean ms 0.69 rp 0.78 pc 2.84)",
// or "w_ms=... (kept: n=12 pixels < min_pixels 30)" when the weights were kept.
EmWeights SolveWeights(const CostTerms& reliable, const CostTerms& view,
                       const EmWeights& previous, const EmOptions& options,
                       std::string* log_line);
// The same with previous = InitialWeights(options).
EmWeights SolveWeights(const CostTerms& reliable, const CostTerms& view,
                       const EmOptions& options, std::string* log_line);

// Largest violation of the KKT conditions of the M-step problem at `weights`, in units of the
// per-pixel objective: primal feasibility (|w_ms - options.w_ms|, |w_rp + w_pc - budget|,
// eta - w_i), dual feasibility (-mu_i) and complementary slackness (|mu_i (w_i - eta)|) for
// i in {rp, pc}, where stationarity c_i + lambda - mu_i = 0 defines mu_i from the multiplier
// lambda of the budget equality, and lambda is chosen to make the largest violation smallest.
// ~0 exactly at the minimisers.
double KktViolation(const std::array<double, 3>& coefficients, const EmWeights& weights,
                    const EmOptions& options);

}  // namespace sdmvs
