#include "mvs/depth/step_agreement.h"

#include <algorithm>
#include <cmath>

namespace sdmvs {

namespace {

// Depth of plane i at its pixel centre, in double (the comparison must not add rounding).
double PlaneDepth(const PackedProblem& p, const std::vector<float>& planes, size_t i) {
  const int x = static_cast<int>(i % p.width), y = static_cast<int>(i / p.width);
  const double rx = (x + 0.5 - p.K[2]) / p.K[0], ry = (y + 0.5 - p.K[3]) / p.K[1];
  const double denom = planes[4 * i] * rx + planes[4 * i + 1] * ry + planes[4 * i + 2];
  return -planes[4 * i + 3] / denom;
}

bool OfColor(const PackedProblem& p, size_t i, int color) {
  const int x = static_cast<int>(i % p.width), y = static_cast<int>(i / p.width);
  return color < 0 || ((x + y) & 1) == color;
}

// Compares the hypotheses of the pixels of `color` (-1: all) into `r`.
void ComparePlanes(const PackedProblem& p, const HypothesisState& a, const HypothesisState& b, int color,
                   const StepTolerances& tol, bool compare_selected, StepAgreement* r) {
  for (size_t i = 0; i < p.num_pixels(); ++i) {
    if (!OfColor(p, i, color)) continue;
    ++r->pixels;
    if (compare_selected && a.selected[i] == b.selected[i]) ++r->same_selected;
    const double da = PlaneDepth(p, a.planes, i), db = PlaneDepth(p, b.planes, i);
    const double depth_diff = std::fabs(da - db) / std::max(std::fabs(da), 1e-30);
    double normal_diff = 0;
    for (int c = 0; c < 3; ++c) normal_diff = std::max(normal_diff, std::fabs(double(a.planes[4 * i + c]) - b.planes[4 * i + c]));
    if (!(depth_diff <= tol.depth && normal_diff <= tol.normal)) continue;
    ++r->same;
    r->max_depth_diff = std::max(r->max_depth_diff, depth_diff);
    const double cost_diff = std::fabs(double(a.costs[i]) - b.costs[i]);
    r->max_cost_diff = std::max(r->max_cost_diff, cost_diff);
    if (cost_diff <= tol.cost) ++r->cost_within;
  }
}

void Sweep(PatchMatchSteps& s, int iteration) {
  for (int color = 0; color < 2; ++color) {
    s.DomainArgmin(color);
    s.Update(color, iteration);
  }
}

}  // namespace

std::vector<StepAgreement> CompareSteps(PatchMatchSteps& a, PatchMatchSteps& b, const PackedProblem& p,
                                        int warmup_sweeps, const StepTolerances& tol) {
  std::vector<StepAgreement> result;
  const size_t N = p.num_pixels();
  a.SetWeights(p.weights[0], p.weights[1], p.weights[2]);
  b.SetWeights(p.weights[0], p.weights[1], p.weights[2]);

  // Init: both from the packed problem alone.
  a.Init();
  b.Init();
  {
    StepAgreement r;
    r.step = "init";
    ComparePlanes(p, a.ReadState(), b.ReadState(), -1, tol, true, &r);
    result.push_back(r);
  }
  HypothesisState state = a.ReadState();
  b.WriteState(state);

  const auto compare_terms = [&](const std::string& step, const std::vector<float>& ta,
                                  const std::vector<float>& tb) {
    StepAgreement r;
    r.step = step;
    r.pixels = N;
    for (size_t i = 0; i < N; ++i) {
      double diff = 0;
      for (int t = 0; t < 3; ++t) diff = std::max(diff, std::fabs(double(ta[t * N + i]) - tb[t * N + i]));
      ++r.same;
      r.max_cost_diff = std::max(r.max_cost_diff, diff);
      if (diff <= tol.cost) ++r.cost_within;
    }
    result.push_back(r);
  };
  if (p.photo_consistency) {
    compare_terms("cost_terms", a.CostTerms(), b.CostTerms());
    // The M-step's path: init keeping every source's C_ms, then the init rescored under other
    // weights, both from the packed problem alone; then back to the state of a plain init.
    compare_terms("init_terms", a.InitKeepingTerms(), b.InitKeepingTerms());
    const float w_rp = 1.5f * p.weights[1] + 0.05f, w_pc = 0.5f * p.weights[2] + 0.05f;
    a.SetWeights(p.weights[0], w_rp, w_pc);
    b.SetWeights(p.weights[0], w_rp, w_pc);
    a.Rescore();
    b.Rescore();
    StepAgreement r;
    r.step = "rescore";
    ComparePlanes(p, a.ReadState(), b.ReadState(), -1, tol, true, &r);
    result.push_back(r);
    a.SetWeights(p.weights[0], p.weights[1], p.weights[2]);
    b.SetWeights(p.weights[0], p.weights[1], p.weights[2]);
    b.WriteState(state);
    a.WriteState(state);
  }

  for (int it = 0; it < warmup_sweeps; ++it) Sweep(a, it);
  StepAgreement domain, update, filter;
  domain.step = "domain_argmin";
  update.step = "update";
  filter.step = "filter";
  for (int color = 0; color < 2; ++color) {
    state = a.ReadState();
    b.WriteState(state);
    a.DomainArgmin(color);
    b.DomainArgmin(color);
    const std::vector<int> wa = a.ReadWinners(), wb = b.ReadWinners();
    for (size_t i = 0; i < N; ++i) {
      if (!OfColor(p, i, color)) continue;
      ++domain.pixels;
      if (std::equal(wa.begin() + 8 * i, wa.begin() + 8 * i + 8, wb.begin() + 8 * i)) {
        ++domain.same;
        ++domain.cost_within;
      }
    }
    b.WriteWinners(wa);
    a.Update(color, warmup_sweeps);
    b.Update(color, warmup_sweeps);
    ComparePlanes(p, a.ReadState(), b.ReadState(), color, tol, true, &update);
  }
  for (int color = 0; color < 2; ++color) {
    state = a.ReadState();
    b.WriteState(state);
    a.Filter(color);
    b.Filter(color);
    ComparePlanes(p, a.ReadState(), b.ReadState(), color, tol, false, &filter);
  }
  result.push_back(domain);
  result.push_back(update);
  result.push_back(filter);

  state = a.ReadState();
  b.WriteState(state);
  PatchMatchOutput oa, ob;
  a.Export(&oa);
  b.Export(&ob);
  StepAgreement exported;
  exported.step = "export";
  exported.pixels = N;
  for (size_t i = 0; i < N; ++i) {
    const double da = oa.depth.data[i], db = ob.depth.data[i];
    const double depth_diff = da == db ? 0.0 : std::fabs(da - db) / std::max(std::fabs(da), 1e-30);
    double normal_diff = 0;
    for (int c = 0; c < 3; ++c) normal_diff = std::max(normal_diff, std::fabs(double(oa.normal.data[c * N + i]) - ob.normal.data[c * N + i]));
    if (!(depth_diff <= tol.depth && normal_diff <= tol.normal)) continue;
    ++exported.same;
    exported.max_depth_diff = std::max(exported.max_depth_diff, depth_diff);
    const double cost_diff = std::fabs(double(oa.cost.data[i]) - ob.cost.data[i]);
    exported.max_cost_diff = std::max(exported.max_cost_diff, cost_diff);
    if (cost_diff <= tol.cost) ++exported.cost_within;
  }
  result.push_back(exported);
  return result;
}

}  // namespace sdmvs
