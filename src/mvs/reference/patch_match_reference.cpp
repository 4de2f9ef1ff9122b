#include "mvs/reference/patch_match_reference.h"

#include <chrono>
#include <numeric>

#include "mvs/reference/filter_reference.h"
#include "mvs/reference/init_reference.h"
#include "mvs/reference/terms_reference.h"
#include "sdmvs/core/error.h"

namespace sdmvs::reference {

std::string DescribeReferenceDevice() {
  return std::string(kReferenceDeviceName) +
         "  scalar C++ PatchMatch (src/mvs/reference), single-threaded host code mirroring every kernel";
}

ReferenceSteps::ReferenceSteps(const PatchMatchOptions& options, const PackedProblem& p)
    : options_(options), p_(p), pb_(MakeProblemView(p, options)) {
  options.Check();
  update_ = MakeUpdateSettings(options, p.view_id);
  domain_settings_.deformed = options.propagation == "deformed";
  domain_settings_.scales = options.prop_scales;
  domain_settings_.patch_side = 47;  // DomainProgramOptions: PROP_PATCH_SIDE=47
  if (domain_settings_.deformed) {
    for (int l = 0; l < options.prop_scales; ++l) {
      domain_levels_.width.push_back(p.boundary_width[l]);
      domain_levels_.height.push_back(p.boundary_height[l]);
      domain_levels_.boundaries.push_back(pb_.boundaries[l]);
    }
  }
  const size_t N = p.num_pixels();
  h_.planes.assign(4 * N, 0.0f);
  h_.costs.assign(N, 0.0f);
  h_.selected.assign(N, 0u);
  h_.evaluations.assign(N, 0u);
  h_.winners.assign(8 * N, -1);
  sample_lanes_.assign(N, 0);
}

void ReferenceSteps::SetWeights(float w_ms, float w_rp, float w_pc) {
  pb_.w_ms = w_ms;
  pb_.w_rp = w_rp;
  pb_.w_pc = w_pc;
}

void ReferenceSteps::Init() { InitEveryPixel(nullptr); }

std::vector<float> ReferenceSteps::InitKeepingTerms() {
  std::vector<float> terms;
  InitEveryPixel(&terms);
  return terms;
}

void ReferenceSteps::InitEveryPixel(std::vector<float>* terms) {
  const uint32_t rng_iteration = RngIteration(p_.pass, 0, 0) - 1u;
  const size_t N = p_.num_pixels();
  const size_t S = static_cast<size_t>(p_.num_sources);
  if (terms != nullptr) {
    kept_ms_.assign(S * N, 0.0f);
    terms->assign(3 * N, 0.0f);
  }
  SourceTerms kept;
  for (int y = 0; y < p_.height; ++y) {
    for (int x = 0; x < p_.width; ++x) {
      const size_t i = static_cast<size_t>(y) * p_.width + x;
      const InitResult r = InitHypothesis(pb_, x, y, p_.use_init, p_.init_depth.data(), p_.init_normal.data(),
                                          rng_iteration, update_.seed_lo, update_.seed_hi, p_.view_id,
                                          terms != nullptr ? &kept : nullptr);
      h_.planes[4 * i + 0] = r.plane.x;
      h_.planes[4 * i + 1] = r.plane.y;
      h_.planes[4 * i + 2] = r.plane.z;
      h_.planes[4 * i + 3] = r.plane.w;
      h_.costs[i] = r.cost;
      h_.selected[i] = r.selected;
      h_.evaluations[i] += r.evaluations;
      sample_lanes_[i] = static_cast<uint16_t>(r.sample_lanes);
      if (terms != nullptr) {
        std::copy(kept.ms.begin(), kept.ms.end(), kept_ms_.begin() + S * i);
        const std::array<float, 3> t = MeanTermsOverSelected(kept, r.selected);
        for (int k = 0; k < 3; ++k) (*terms)[k * N + i] = t[k];
      }
    }
  }
}

void ReferenceSteps::Rescore() {
  const size_t S = static_cast<size_t>(p_.num_sources);
  Require(kept_ms_.size() == S * p_.num_pixels(),
          p_.view + ": internal error: Rescore before InitKeepingTerms");
  for (int y = 0; y < p_.height; ++y) {
    for (int x = 0; x < p_.width; ++x) {
      const size_t i = static_cast<size_t>(y) * p_.width + x;
      const Vec4 plane{h_.planes[4 * i], h_.planes[4 * i + 1], h_.planes[4 * i + 2], h_.planes[4 * i + 3]};
      RescoreHypothesis(pb_, x, y, plane, kept_ms_.data() + S * i, &h_.costs[i], &h_.selected[i]);
    }
  }
}

std::vector<float> ReferenceSteps::CostTerms() {
  const size_t N = p_.num_pixels();
  std::vector<float> terms(3 * N);
  for (int y = 0; y < p_.height; ++y) {
    for (int x = 0; x < p_.width; ++x) {
      const size_t i = static_cast<size_t>(y) * p_.width + x;
      const Vec4 plane{h_.planes[4 * i], h_.planes[4 * i + 1], h_.planes[4 * i + 2], h_.planes[4 * i + 3]};
      const std::array<float, 3> t = CostTermsAt(pb_, x, y, plane, h_.selected[i]);
      terms[i] = t[0];
      terms[N + i] = t[1];
      terms[2 * N + i] = t[2];
    }
  }
  return terms;
}

void ReferenceSteps::DomainArgmin(int color) {
  const std::vector<int> winners =
      reference::DomainArgmin(h_.costs, p_.width, p_.height, p_.labels, domain_levels_, domain_settings_,
                              color, update_.skip_unmatched ? &h_.evaluations : nullptr);
  for (int y = 0; y < p_.height; ++y) {
    for (int x = (y & 1) ^ color; x < p_.width; x += 2) {
      const size_t i = static_cast<size_t>(y) * p_.width + x;
      std::copy(winners.begin() + 8 * i, winners.begin() + 8 * i + 8, h_.winners.begin() + 8 * i);
    }
  }
}

void ReferenceSteps::Update(int color, int iteration) {
  const uint32_t rng_iteration = RngIteration(p_.pass, iteration, color);
  // Pixels of one colour read only the other colour (and themselves): any order gives the
  // kernel's result.
  for (int y = 0; y < p_.height; ++y) {
    for (int x = (y & 1) ^ color; x < p_.width; x += 2) {
      CheckerboardUpdatePixel(pb_, update_, x, y, iteration, rng_iteration, &h_);
    }
  }
}

void ReferenceSteps::Filter(int color) {
  for (int y = 0; y < p_.height; ++y) {
    for (int x = (y & 1) ^ color; x < p_.width; x += 2) {
      MedianFilterPixel(pb_.K, p_.width, p_.height, h_.planes.data(), h_.costs.data(),
                        options_.filter_min_cost, x, y);
    }
  }
}

void ReferenceSteps::Export(PatchMatchOutput* out) {
  const int W = p_.width, H = p_.height;
  const size_t N = p_.num_pixels();
  out->depth = DenseMap(W, H, 1);
  out->normal = DenseMap(W, H, 3);
  out->cost = DenseMap(W, H, 1);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const size_t i = static_cast<size_t>(y) * W + x;
      const Vec4 plane{h_.planes[4 * i], h_.planes[4 * i + 1], h_.planes[4 * i + 2], h_.planes[4 * i + 3]};
      out->depth.data[i] = ExportDepth(pb_.K, plane, x, y);
      out->normal.data[i] = plane.x;
      out->normal.data[N + i] = plane.y;
      out->normal.data[2 * N + i] = plane.z;
      out->cost.data[i] = h_.costs[i];
    }
  }
  out->evaluations = std::accumulate(h_.evaluations.begin(), h_.evaluations.end(), 0.0);
  out->samples = 0;
  for (size_t i = 0; i < N; ++i) out->samples += static_cast<double>(h_.evaluations[i]) * sample_lanes_[i];
}

HypothesisState ReferenceSteps::ReadState() {
  HypothesisState s;
  s.planes = h_.planes;
  s.costs = h_.costs;
  s.selected = h_.selected;
  s.evaluations = h_.evaluations;
  return s;
}

void ReferenceSteps::WriteState(const HypothesisState& s) {
  const size_t N = p_.num_pixels();
  Require(s.planes.size() == 4 * N && s.costs.size() == N && s.selected.size() == N &&
              s.evaluations.size() == N,
          p_.view + ": hypothesis state of the wrong size");
  h_.planes = s.planes;
  h_.costs = s.costs;
  h_.selected = s.selected;
  h_.evaluations = s.evaluations;
}

std::vector<int> ReferenceSteps::ReadWinners() { return h_.winners; }

std::vector<uint16_t> ReferenceSteps::ReadSampleLanes() { return sample_lanes_; }

void ReferenceSteps::WriteWinners(const std::vector<int>& winners) {
  Require(winners.size() == 8 * p_.num_pixels(), p_.view + ": domain winners of the wrong size");
  h_.winners = winners;
}

PatchMatchReference::PatchMatchReference(const PatchMatchOptions& options) : options_(options) {
  options.Check();
}

PatchMatchOutput PatchMatchReference::Run(const PatchMatchInput& in) {
  const auto start = std::chrono::steady_clock::now();
  const PatchMatchOptions options = options_.ForPass(in.geometric);
  const PackedProblem problem = PackProblem(in, options);
  ReferenceSteps steps(options, problem);
  PatchMatchOutput out;
  RunPatchMatchSchedule(steps, problem, options, in.em_pixels, &out);
  out.device_bytes = 0;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace sdmvs::reference
