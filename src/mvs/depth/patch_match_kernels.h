// KernelSteps: the PatchMatch steps as OpenCL kernels on one device (kernels/*.cl). The
// constructor builds (or takes from the cache) the programs for the options and the problem's
// source count, allocates the device buffers through the context's accounting (sizes from
// PatchMatchBuffers::For, checked against the packed arrays), uploads the packed problem and
// computes the reference's boundary distances on the device.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "cl/context.h"
#include "mvs/depth/patch_match_steps.h"

namespace sdmvs {

class KernelSteps : public PatchMatchSteps {
 public:
  // `problem` must outlive this object.
  KernelSteps(ocl::ClContext& context, const PatchMatchOptions& options, const PackedProblem& problem);
  ~KernelSteps() override;
  KernelSteps(const KernelSteps&) = delete;
  KernelSteps& operator=(const KernelSteps&) = delete;

  std::string Name() const override;
  void SetWeights(float w_ms, float w_rp, float w_pc) override;
  void Init() override;
  std::vector<float> CostTerms() override;
  std::vector<float> InitKeepingTerms() override;
  void Rescore() override;
  void DomainArgmin(int color) override;
  void Update(int color, int iteration) override;
  void Filter(int color) override;
  void Export(PatchMatchOutput* out) override;
  HypothesisState ReadState() override;
  void WriteState(const HypothesisState& state) override;
  std::vector<int> ReadWinners() override;
  void WriteWinners(const std::vector<int>& winners) override;
  std::vector<uint16_t> ReadSampleLanes() override;

  // Device bytes of the buffers this object holds now (the cost-terms buffers from their first
  // use).
  uint64_t device_bytes() const;
  // The buffer sizes PatchMatchBuffers::For plans for `problem`.
  static PatchMatchPassShape PassShape(const PackedProblem& problem);

 private:
  cl::Buffer Make(uint64_t bytes, const std::string& what);
  void SetProblemArgs(cl::Kernel& kernel);
  void LaunchInit(bool keep_terms);
  void AllocateTerms(bool source_costs);  // terms_buffer_, and source_costs_ when asked
  std::vector<float> ReadTerms();          // terms_buffer_ to the host

  ocl::ClContext& ctx_;
  const PatchMatchOptions options_;
  const PackedProblem& p_;
  float w_ms_ = 1, w_rp_ = 0, w_pc_ = 0;
  PatchMatchBuffers plan_;        // allocation sizes
  uint64_t bytes_before_ = 0;     // the context's allocated bytes before this object's buffers
  std::vector<std::pair<cl::Buffer, size_t>> owned_;
  cl::Kernel init_, rescore_, update_, filter_, export_, terms_, domain_;
  cl::Buffer images_, params_, info_, depths_, planes_, costs_, selected_, evals_,
      sample_lanes_, winners_, labels_, boundaries_, init_depth_, init_normal_, prior_, out_depth_, out_normal_, out_cost_,
      terms_buffer_, source_costs_;
};

}  // namespace sdmvs
