// The scalar C++ reference PatchMatch (`--device reference`): every kernel of one pass mirrored
// step by step on the host, single-threaded, from the same packed problem the OpenCL driver
// uploads (problem_packing.h) and with the same counter-based random streams, so it follows the
// kernels up to float rounding. Meant for small images: the cross-device suite compares it with
// every OpenCL device (tests/xdev, bench/cross_device), which is how a CPU-only machine checks
// the kernels end to end.
#pragma once
#include <string>
#include <vector>

#include "mvs/depth/patch_match_steps.h"
#include "mvs/reference/domain_reference.h"
#include "mvs/reference/init_reference.h"
#include "mvs/reference/problem_reference.h"
#include "mvs/reference/update_reference.h"

namespace sdmvs::reference {

// The --device spelling and the description the banner and reports print.
constexpr char kReferenceDeviceName[] = "reference";
std::string DescribeReferenceDevice();

class ReferenceSteps : public PatchMatchSteps {
 public:
  // `problem` must outlive this object.
  ReferenceSteps(const PatchMatchOptions& options, const PackedProblem& problem);

  std::string Name() const override { return kReferenceDeviceName; }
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

 private:
  const PatchMatchOptions options_;
  const PackedProblem& p_;
  ProblemView pb_;
  UpdateSettings update_;
  DomainSettings domain_settings_;
  DomainLevels domain_levels_;
  // Init (terms == nullptr), or InitKeepingTerms: also keeps every source's terms and writes
  // the cost terms (3 N) to *terms.
  void InitEveryPixel(std::vector<float>* terms);

  HypothesisBuffers h_;
  std::vector<float> kept_ms_;  // num_sources C_ms,j per pixel, by InitKeepingTerms
  std::vector<uint16_t> sample_lanes_;  // per pixel, by the last Init
};

// Same contract as sdmvs::PatchMatch::Run (device_bytes is 0).
class PatchMatchReference {
 public:
  explicit PatchMatchReference(const PatchMatchOptions& options);
  PatchMatchOutput Run(const PatchMatchInput& input);

 private:
  PatchMatchOptions options_;
};

}  // namespace sdmvs::reference
