#include "mvs/depth/patch_match_steps.h"

#include "sdmvs/mvs/em/em_weights.h"

namespace sdmvs {

void RunPatchMatchSchedule(PatchMatchSteps& steps, const PackedProblem& problem,
                           const PatchMatchOptions& opt,
                           const std::vector<Eigen::Vector2i>* em_pixels, PatchMatchOutput* out,
                           const SweepObserver& observer) {
  float w_ms = problem.weights[0], w_rp = problem.weights[1], w_pc = problem.weights[2];
  steps.SetWeights(w_ms, w_rp, w_pc);
  out->em_log.clear();
  if (!problem.m_step || em_pixels == nullptr) {
    steps.Init();
  } else {
    // M-step on the previous pass's hypotheses (loaded by the init step). Without the kept
    // source costs, the new weights need an init again: more NCC work, the same state.
    std::vector<float> terms;
    if (problem.keep_source_costs) {
      terms = steps.InitKeepingTerms();
    } else {
      steps.Init();
      terms = steps.CostTerms();
    }
    const int W = problem.width, H = problem.height;
    const size_t N = problem.num_pixels();
    CostTerms samples, view;
    view.ms.assign(terms.begin(), terms.begin() + N);
    view.rp.assign(terms.begin() + N, terms.begin() + 2 * N);
    view.pc.assign(terms.begin() + 2 * N, terms.begin() + 3 * N);
    for (const Eigen::Vector2i& p : *em_pixels) {
      if (p.x() < 0 || p.x() >= W || p.y() < 0 || p.y() >= H) continue;
      const size_t i = static_cast<size_t>(p.y()) * W + p.x();
      samples.ms.push_back(terms[i]);
      samples.rp.push_back(terms[N + i]);
      samples.pc.push_back(terms[2 * N + i]);
    }
    EmOptions em;
    em.eta = opt.em_eta;
    em.w_ms = opt.weight_ms;
    em.w_rp = opt.weight_rp;
    em.w_pc = opt.weight_pc;
    EmWeights previous;
    previous.w_ms = w_ms;
    previous.w_rp = w_rp;
    previous.w_pc = w_pc;
    const EmWeights solved = SolveWeights(samples, view, previous, em, &out->em_log);
    w_ms = solved.w_ms;
    w_rp = solved.w_rp;
    w_pc = solved.w_pc;
    steps.SetWeights(w_ms, w_rp, w_pc);
    // The loaded hypotheses under the new weights.
    if (problem.keep_source_costs) {
      steps.Rescore();
    } else {
      steps.Init();
    }
  }
  out->weights = {w_ms, w_rp, w_pc};

  // Pass 0 starts from random planes; every later pass (the geometric ones, and the
  // working-size photometric pass of the coarse-to-fine schedule) from the previous pass's.
  const int iterations = problem.pass > 0 ? opt.num_geom_iterations : opt.num_iterations;
  for (int it = 0; it < iterations; ++it) {
    for (int color = 0; color < 2; ++color) {
      steps.DomainArgmin(color);
      if (observer) observer(it, color, false);
      steps.Update(color, it);
      if (observer) observer(it, color, true);
    }
  }
  if (opt.filter) {
    for (int color = 0; color < 2; ++color) steps.Filter(color);
  }
  steps.Export(out);
}

}  // namespace sdmvs
