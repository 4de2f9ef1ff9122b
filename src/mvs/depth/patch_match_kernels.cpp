// OpenCL side of the PatchMatch steps: buffers, argument binding and launch geometry of every
// PatchMatch kernel (DESIGN §3, §3.1, §3.10).
#include "mvs/depth/patch_match_kernels.h"

#include <numeric>

#include "mvs/depth/patch_match_programs.h"
#include "sdmvs/core/error.h"
#include "mvs/depth/boundary_kernel.h"

namespace sdmvs {

namespace {

const std::vector<std::string> kDomainFiles = {"common.cl", "domains.cl"};
// Kernel files of one PatchMatch program, in dependency order.
const std::vector<std::string> kPatchMatchFiles = {
    "common.cl", "cost.cl",      "problem.cl", "view_selection.cl",
    "refine.cl", "propagate.cl", "init.cl",    "filter.cl", "terms.cl"};

constexpr int kFirst = 16;  // first kernel-specific argument after PROBLEM_ARGS

size_t RoundUp(size_t value, size_t multiple) { return (value + multiple - 1) / multiple * multiple; }

template <typename T>
size_t Bytes(const std::vector<T>& v) {
  return v.size() * sizeof(T);
}

}  // namespace

KernelSteps::KernelSteps(ocl::ClContext& ctx, const PatchMatchOptions& options, const PackedProblem& p)
    : ctx_(ctx), options_(options), p_(p) {
  const size_t N = p.num_pixels();
  // Correctly rounded division and sqrt where the device has them: with the portable math of
  // kernels/common.cl every such device computes the same bits as the C++ reference.
  const std::string exact = CorrectlyRoundedOption(ctx.device());
  cl::Program& program = ctx.Program(
      kPatchMatchFiles, PatchMatchProgramOptions(options, p.num_sources) + exact + CacheHintOption(ctx.info().type));
  init_ = ctx.Kernel(program, "InitHypotheses");
  rescore_ = ctx.Kernel(program, "RescoreHypotheses");
  update_ = ctx.Kernel(program, "CheckerboardUpdate");
  filter_ = ctx.Kernel(program, "CheckerboardMedianFilter");
  export_ = ctx.Kernel(program, "ExportMaps");
  terms_ = ctx.Kernel(program, "ExportCostTerms");
  cl::Program& domain_program = ctx.Program(kDomainFiles, DomainProgramOptions(options, ctx.info().type) + exact);
  domain_ = ctx.Kernel(domain_program, "DomainArgmin");

  // Allocation sizes come from PatchMatchBuffers, the function the depth stage's memory
  // estimate uses; the packed host arrays must agree with it.
  plan_ = PatchMatchBuffers::For(PassShape(p), options);
  const auto agrees = [&](uint64_t planned, size_t actual, const char* what) {
    Require(planned == actual, p.view + ": internal error: the memory plan has " +
                                   std::to_string(planned) + " bytes for " + what + ", the host " +
                                   std::to_string(actual));
  };
  agrees(plan_.images, Bytes(p.images), "image pyramids");
  agrees(plan_.params, Bytes(p.params), "camera parameters");
  agrees(plan_.info, Bytes(p.info), "the view table");
  agrees(plan_.depths, Bytes(p.depths), "source depth maps");
  agrees(plan_.labels, Bytes(p.labels), "instance labels");
  agrees(plan_.init_depth, Bytes(p.init_depth), "initial depths");
  agrees(plan_.init_normal, Bytes(p.init_normal), "initial normals");
  agrees(plan_.prior, Bytes(p.prior), "planar prior");

  bytes_before_ = ctx.bytes_allocated();
  images_ = Make(plan_.images, "image pyramids");
  params_ = Make(plan_.params, "camera parameters");
  info_ = Make(plan_.info, "view table");
  depths_ = Make(plan_.depths, "source depth maps");
  planes_ = Make(plan_.planes, "plane hypotheses");
  costs_ = Make(plan_.costs, "costs");
  selected_ = Make(plan_.selected, "selected views");
  evals_ = Make(plan_.evals, "evaluation counters");
  sample_lanes_ = Make(plan_.sample_lanes, "sample lanes");
  winners_ = Make(plan_.winners, "domain winners");
  labels_ = Make(plan_.labels, "instance labels");
  boundaries_ = Make(plan_.boundaries, "boundary distances");
  init_depth_ = Make(plan_.init_depth, "initial depths");
  init_normal_ = Make(plan_.init_normal, "initial normals");
  prior_ = Make(plan_.prior, "planar prior");
  out_depth_ = Make(plan_.out_depth, "output depths");
  out_normal_ = Make(plan_.out_normal, "output normals");
  out_cost_ = Make(plan_.out_cost, "output costs");

  cl::CommandQueue& q = ctx.queue();
  try {
    q.enqueueWriteBuffer(images_, CL_FALSE, 0, Bytes(p.images), p.images.data());
    q.enqueueWriteBuffer(params_, CL_FALSE, 0, Bytes(p.params), p.params.data());
    q.enqueueWriteBuffer(info_, CL_FALSE, 0, Bytes(p.info), p.info.data());
    q.enqueueWriteBuffer(depths_, CL_FALSE, 0, Bytes(p.depths), p.depths.data());
    q.enqueueWriteBuffer(init_depth_, CL_FALSE, 0, Bytes(p.init_depth), p.init_depth.data());
    q.enqueueWriteBuffer(init_normal_, CL_FALSE, 0, Bytes(p.init_normal), p.init_normal.data());
    q.enqueueWriteBuffer(prior_, CL_FALSE, 0, Bytes(p.prior), p.prior.data());
    q.enqueueWriteBuffer(labels_, CL_FALSE, 0, Bytes(p.labels), p.labels.data());
    q.enqueueFillBuffer(evals_, cl_uint(0), 0, N * sizeof(cl_uint));
    q.enqueueFillBuffer(sample_lanes_, cl_ushort(0), 0, N * sizeof(cl_ushort));
    q.enqueueFillBuffer(winners_, cl_int(-1), 0, 8 * N * sizeof(cl_int));
    q.enqueueFillBuffer(boundaries_, cl_uchar4{{0, 0, 0, 0}}, 0, p.labels.size() * sizeof(cl_uchar4));
  } catch (const cl::Error& e) {
    ctx.Fail(e, "uploading the images of " + p.view);
  }
  for (int l = 0; l < p.boundary_levels; ++l) {
    EnqueueBoundaryDistances(ctx, labels_, boundaries_, p.boundary_width[l], p.boundary_height[l],
                             p.boundary_offset[l], p.boundary_width[l]);
  }
  SetWeights(p.weights[0], p.weights[1], p.weights[2]);
}

KernelSteps::~KernelSteps() {
  for (auto& b : owned_) ctx_.Release(b.second);
}

cl::Buffer KernelSteps::Make(uint64_t bytes, const std::string& what) {
  cl::Buffer b = ctx_.Allocate(static_cast<size_t>(bytes), what + " of " + p_.view);
  owned_.emplace_back(b, static_cast<size_t>(bytes));
  return b;
}

uint64_t KernelSteps::device_bytes() const { return ctx_.bytes_allocated() - bytes_before_; }

PatchMatchPassShape KernelSteps::PassShape(const PackedProblem& p) {
  PatchMatchPassShape shape;
  shape.width = p.width;
  shape.height = p.height;
  for (int j = 1; j <= p.num_sources; ++j) {
    shape.sources.push_back({p.info[j * kViewInfoStride], p.info[j * kViewInfoStride + 1]});
  }
  shape.geometric = p.geometric;
  shape.use_init = p.use_init;
  shape.em_step = p.m_step;
  shape.keep_source_costs = p.keep_source_costs;
  return shape;
}

std::string KernelSteps::Name() const { return ctx_.info().Id() + " " + ctx_.info().name; }

// Arguments 0..15 of every PatchMatch kernel (PROBLEM_ARGS in kernels/problem.cl).
void KernelSteps::SetProblemArgs(cl::Kernel& k) {
  const cl_float4 K = {{p_.K[0], p_.K[1], p_.K[2], p_.K[3]}};
  k.setArg(0, images_);
  k.setArg(1, p_.width);
  k.setArg(2, p_.height);
  k.setArg(3, K);
  k.setArg(4, params_);
  k.setArg(5, info_);
  k.setArg(6, boundaries_);
  k.setArg(7, depths_);
  k.setArg(8, cl_int(p_.geometric ? 1 : 0));
  k.setArg(9, w_ms_);
  k.setArg(10, w_rp_);
  k.setArg(11, w_pc_);
  k.setArg(12, options_.geom_max_cost);
  k.setArg(13, p_.depth_min);
  k.setArg(14, p_.depth_max);
  k.setArg(15, prior_);
}

void KernelSteps::SetWeights(float w_ms, float w_rp, float w_pc) {
  w_ms_ = w_ms;
  w_rp_ = w_rp;
  w_pc_ = w_pc;
  SetProblemArgs(init_);
  SetProblemArgs(rescore_);
  SetProblemArgs(update_);
  SetProblemArgs(terms_);
}

void KernelSteps::Init() { LaunchInit(false); }

void KernelSteps::LaunchInit(bool keep_terms) {
  const cl_uint seed_lo = static_cast<cl_uint>(options_.seed & 0xffffffffu);
  const cl_uint seed_hi = static_cast<cl_uint>(options_.seed >> 32);
  init_.setArg(kFirst + 0, planes_);
  init_.setArg(kFirst + 1, costs_);
  init_.setArg(kFirst + 2, selected_);
  init_.setArg(kFirst + 3, evals_);
  init_.setArg(kFirst + 4, init_depth_);
  init_.setArg(kFirst + 5, init_normal_);
  init_.setArg(kFirst + 6, cl_int(p_.use_init ? 1 : 0));
  init_.setArg(kFirst + 7, cl_uint(RngIteration(p_.pass, 0, 0) - 1u));
  init_.setArg(kFirst + 8, seed_lo);
  init_.setArg(kFirst + 9, seed_hi);
  init_.setArg(kFirst + 10, cl_uint(p_.view_id));
  init_.setArg(kFirst + 11, cl_int(keep_terms ? 1 : 0));
  // Without keep_terms the kernel writes neither output: any buffer stands in.
  init_.setArg(kFirst + 12, keep_terms ? source_costs_ : costs_);
  init_.setArg(kFirst + 13, keep_terms ? terms_buffer_ : costs_);
  init_.setArg(kFirst + 14, sample_lanes_);
  ctx_.Launch(init_, cl::NDRange(RoundUp(p_.width, 16), RoundUp(p_.height, 4)), cl::NDRange(16, 4));
}

void KernelSteps::AllocateTerms(bool source_costs) {
  const size_t N = p_.num_pixels();
  // Allocated on first use only: most passes have no M-step. The plan has them for an M-step
  // pass; the cross-device suite may also ask for the terms of another pass.
  if (terms_buffer_() == nullptr) {
    terms_buffer_ = Make(plan_.terms > 0 ? plan_.terms : 3 * N * sizeof(float), "cost terms");
  }
  if (source_costs && source_costs_() == nullptr) {
    source_costs_ = Make(plan_.source_costs > 0 ? plan_.source_costs
                                                : static_cast<uint64_t>(p_.num_sources) * N * sizeof(float),
                         "per-source matching costs");
  }
}

std::vector<float> KernelSteps::ReadTerms() {
  const size_t N = p_.num_pixels();
  std::vector<float> terms(3 * N);
  try {
    ctx_.queue().enqueueReadBuffer(terms_buffer_, CL_TRUE, 0, 3 * N * sizeof(float), terms.data());
  } catch (const cl::Error& e) {
    ctx_.Fail(e, "reading the cost terms of " + p_.view);
  }
  return terms;
}

std::vector<float> KernelSteps::CostTerms() {
  AllocateTerms(false);
  terms_.setArg(kFirst + 0, planes_);
  terms_.setArg(kFirst + 1, selected_);
  terms_.setArg(kFirst + 2, terms_buffer_);
  ctx_.Launch(terms_, cl::NDRange(RoundUp(p_.width, 16), RoundUp(p_.height, 4)), cl::NDRange(16, 4));
  return ReadTerms();
}

std::vector<float> KernelSteps::InitKeepingTerms() {
  AllocateTerms(true);
  LaunchInit(true);
  return ReadTerms();
}

void KernelSteps::Rescore() {
  Require(source_costs_() != nullptr, p_.view + ": internal error: Rescore before InitKeepingTerms");
  rescore_.setArg(kFirst + 0, planes_);
  rescore_.setArg(kFirst + 1, costs_);
  rescore_.setArg(kFirst + 2, selected_);
  rescore_.setArg(kFirst + 3, source_costs_);
  ctx_.Launch(rescore_, cl::NDRange(RoundUp(p_.width, 16), RoundUp(p_.height, 4)), cl::NDRange(16, 4));
}

void KernelSteps::DomainArgmin(int color) {
  SetDomainKernelArgs(domain_, costs_, p_.width, p_.height, labels_, boundaries_, p_.boundary_width,
                      p_.boundary_height, p_.boundary_offset, winners_, evals_);
  domain_.setArg(8, cl_int(color));
  ctx_.Launch(domain_, DomainGlobalSize(p_.width, p_.height), DomainLocalSize());
}

void KernelSteps::Update(int color, int iteration) {
  update_.setArg(kFirst + 0, planes_);
  update_.setArg(kFirst + 1, costs_);
  update_.setArg(kFirst + 2, selected_);
  update_.setArg(kFirst + 3, evals_);
  update_.setArg(kFirst + 4, winners_);
  update_.setArg(kFirst + 5, cl_int(color));
  update_.setArg(kFirst + 6, cl_int(iteration));
  update_.setArg(kFirst + 7, cl_uint(RngIteration(p_.pass, iteration, color)));
  update_.setArg(kFirst + 8, static_cast<cl_uint>(options_.seed & 0xffffffffu));
  update_.setArg(kFirst + 9, static_cast<cl_uint>(options_.seed >> 32));
  update_.setArg(kFirst + 10, cl_uint(p_.view_id));
  ctx_.Launch(update_, cl::NDRange(RoundUp((p_.width + 1) / 2, 16), RoundUp(p_.height, 4)),
              cl::NDRange(16, 4));
}

void KernelSteps::Filter(int color) {
  const cl_float4 K = {{p_.K[0], p_.K[1], p_.K[2], p_.K[3]}};
  filter_.setArg(0, p_.width);
  filter_.setArg(1, p_.height);
  filter_.setArg(2, K);
  filter_.setArg(3, planes_);
  filter_.setArg(4, costs_);
  filter_.setArg(5, options_.filter_min_cost);
  filter_.setArg(6, cl_int(color));
  ctx_.Launch(filter_, cl::NDRange(RoundUp((p_.width + 1) / 2, 16), RoundUp(p_.height, 4)),
              cl::NDRange(16, 4));
}

void KernelSteps::Export(PatchMatchOutput* out) {
  const int W = p_.width, H = p_.height;
  const size_t N = p_.num_pixels();
  const cl_float4 K = {{p_.K[0], p_.K[1], p_.K[2], p_.K[3]}};
  export_.setArg(0, W);
  export_.setArg(1, H);
  export_.setArg(2, K);
  export_.setArg(3, planes_);
  export_.setArg(4, costs_);
  export_.setArg(5, out_depth_);
  export_.setArg(6, out_normal_);
  export_.setArg(7, out_cost_);
  ctx_.Launch(export_, cl::NDRange(RoundUp(W, 16), RoundUp(H, 4)), cl::NDRange(16, 4));
  out->depth = DenseMap(W, H, 1);
  out->normal = DenseMap(W, H, 3);
  out->cost = DenseMap(W, H, 1);
  std::vector<cl_uint> evals(N);
  std::vector<cl_ushort> lanes(N);
  try {
    cl::CommandQueue& q = ctx_.queue();
    q.enqueueReadBuffer(out_depth_, CL_FALSE, 0, N * sizeof(float), out->depth.data.data());
    q.enqueueReadBuffer(out_normal_, CL_FALSE, 0, 3 * N * sizeof(float), out->normal.data.data());
    q.enqueueReadBuffer(out_cost_, CL_FALSE, 0, N * sizeof(float), out->cost.data.data());
    q.enqueueReadBuffer(sample_lanes_, CL_FALSE, 0, N * sizeof(cl_ushort), lanes.data());
    q.enqueueReadBuffer(evals_, CL_TRUE, 0, N * sizeof(cl_uint), evals.data());
  } catch (const cl::Error& e) {
    ctx_.Fail(e, "reading back the maps of " + p_.view);
  }
  out->evaluations = std::accumulate(evals.begin(), evals.end(), 0.0);
  out->samples = 0;
  for (size_t i = 0; i < N; ++i) out->samples += static_cast<double>(evals[i]) * lanes[i];
}

HypothesisState KernelSteps::ReadState() {
  const size_t N = p_.num_pixels();
  HypothesisState s;
  s.planes.resize(4 * N);
  s.costs.resize(N);
  s.selected.resize(N);
  s.evaluations.resize(N);
  try {
    cl::CommandQueue& q = ctx_.queue();
    q.enqueueReadBuffer(planes_, CL_FALSE, 0, 4 * N * sizeof(float), s.planes.data());
    q.enqueueReadBuffer(costs_, CL_FALSE, 0, N * sizeof(float), s.costs.data());
    q.enqueueReadBuffer(selected_, CL_FALSE, 0, N * sizeof(cl_uint), s.selected.data());
    q.enqueueReadBuffer(evals_, CL_TRUE, 0, N * sizeof(cl_uint), s.evaluations.data());
  } catch (const cl::Error& e) {
    ctx_.Fail(e, "reading the hypotheses of " + p_.view);
  }
  return s;
}

void KernelSteps::WriteState(const HypothesisState& s) {
  const size_t N = p_.num_pixels();
  Require(s.planes.size() == 4 * N && s.costs.size() == N && s.selected.size() == N &&
              s.evaluations.size() == N,
          p_.view + ": hypothesis state of the wrong size");
  try {
    cl::CommandQueue& q = ctx_.queue();
    q.enqueueWriteBuffer(planes_, CL_FALSE, 0, 4 * N * sizeof(float), s.planes.data());
    q.enqueueWriteBuffer(costs_, CL_FALSE, 0, N * sizeof(float), s.costs.data());
    q.enqueueWriteBuffer(selected_, CL_FALSE, 0, N * sizeof(cl_uint), s.selected.data());
    q.enqueueWriteBuffer(evals_, CL_TRUE, 0, N * sizeof(cl_uint), s.evaluations.data());
  } catch (const cl::Error& e) {
    ctx_.Fail(e, "writing the hypotheses of " + p_.view);
  }
}

std::vector<uint16_t> KernelSteps::ReadSampleLanes() {
  std::vector<uint16_t> lanes(p_.num_pixels());
  try {
    ctx_.queue().enqueueReadBuffer(sample_lanes_, CL_TRUE, 0, lanes.size() * sizeof(cl_ushort), lanes.data());
  } catch (const cl::Error& e) {
    ctx_.Fail(e, "reading the sample lanes of " + p_.view);
  }
  return lanes;
}

std::vector<int> KernelSteps::ReadWinners() {
  std::vector<int> winners(8 * p_.num_pixels());
  try {
    ctx_.queue().enqueueReadBuffer(winners_, CL_TRUE, 0, winners.size() * sizeof(cl_int), winners.data());
  } catch (const cl::Error& e) {
    ctx_.Fail(e, "reading the domain winners of " + p_.view);
  }
  return winners;
}

void KernelSteps::WriteWinners(const std::vector<int>& winners) {
  Require(winners.size() == 8 * p_.num_pixels(), p_.view + ": domain winners of the wrong size");
  try {
    ctx_.queue().enqueueWriteBuffer(winners_, CL_TRUE, 0, winners.size() * sizeof(cl_int), winners.data());
  } catch (const cl::Error& e) {
    ctx_.Fail(e, "writing the domain winners of " + p_.view);
  }
}

}  // namespace sdmvs
