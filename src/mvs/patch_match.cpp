// Host driver of the PatchMatch kernels: packs one problem's image pyramids, labels and
// boundary distances, uploads them once, runs init, the red/black iterations (domain search,
// then update) and the median filter, and reads the maps back (DESIGN §3, §3.1, §3.10).
#include "sdmvs/mvs/patch_match.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <numeric>
#include <sstream>

#include "cl/context.h"
#include "mvs/patch_match_programs.h"
#include "mvs/pyramid.h"
#include "mvs/source_params.h"
#include "sdmvs/core/error.h"
#include "sdmvs/mvs/em_weights.h"
#include "seg/boundary_distances_cl.h"

namespace sdmvs {

namespace {

const std::vector<std::string> kDomainFiles = {"domains.cl"};
// Kernel files of one PatchMatch program, in dependency order.
const std::vector<std::string> kPatchMatchFiles = {
    "common.cl", "cost.cl",      "problem.cl", "view_selection.cl",
    "refine.cl", "propagate.cl", "init.cl",    "filter.cl", "terms.cl"};

constexpr int kViewInfoStride = 12;  // kernels/cost.cl VIEW_INFO_STRIDE
constexpr int kViewInfoExtra = 9;    // kernels/cost.cl VIEW_INFO_EXTRA
constexpr int kMaxLevels = 3;

std::string FloatLiteral(float value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.9ef", static_cast<double>(value));
  return buffer;
}

size_t RoundUp(size_t value, size_t multiple) { return (value + multiple - 1) / multiple * multiple; }

// Keys of the RNG streams: pass, iteration and colour never collide for < 512 iterations.
uint32_t RngIteration(int pass, int iteration, int color) {
  return static_cast<uint32_t>(pass) * 1024u + static_cast<uint32_t>(iteration) * 2u +
         static_cast<uint32_t>(color) + 1u;
}

// Pyramid levels whose boundary distances the kernels read.
int BoundaryLevels(const PatchMatchOptions& o) {
  int levels = 0;
  if (o.cost_patch == "deformed") levels = std::max(levels, o.cost_scales);
  if (o.propagation == "deformed") levels = std::max(levels, o.prop_scales);
  return levels;
}

}  // namespace

std::string PatchMatchProgramOptions(const PatchMatchOptions& options, int num_sources) {
  std::ostringstream s;
  s << "-cl-std=CL1.2 -DNUM_SOURCES=" << num_sources
    << " -DNUM_VIEW_SAMPLES=" << options.num_view_samples
    << " -DWINDOW_RADIUS=" << options.window_radius << " -DWINDOW_STEP=" << options.window_step
    << " -DSIGMA_SPATIAL=" << FloatLiteral(options.sigma_spatial)
    << " -DSIGMA_COLOR=" << FloatLiteral(options.sigma_color)
    << " -DCOST_SCALES=" << options.cost_scales;
  if (options.cost_patch == "deformed") s << " -DCOST_PATCH_DEFORMED";
  if (options.refine == "none") s << " -DREFINE_NONE";
  if (options.refine == "gipuma") s << " -DREFINE_GIPUMA";
  if (options.refine == "spherical") s << " -DREFINE_SPHERICAL";
  if (options.min_texture > 0) {
    s << " -DMIN_REF_VARIANCE=" << FloatLiteral(std::max(1e-5f, options.min_texture * options.min_texture));
  }
  return s.str();
}

std::string DomainProgramOptions(const PatchMatchOptions& options, const std::string& device_type) {
  std::string s = std::string("-cl-std=CL1.2 ") +
                  (options.propagation == "deformed" ? "-DPROPAGATION_DEFORMED" : "-DPROPAGATION_ACMMP") +
                  " -DPROP_SCALES=" + std::to_string(options.prop_scales) +
                  " -DPROP_PATCH_SIDE=47 -DDOMAIN_TILE=" + std::to_string(kDomainTile) +
                  " -DDOMAIN_CHUNK=" + std::to_string(kDomainChunk);
  const bool serial = options.domain_search == "serial" ||
                      (options.domain_search == "auto" && device_type == "cpu");
  if (serial) s += " -DDOMAIN_SEARCH_SERIAL";
  return s;
}

void SetDomainKernelArgs(cl::Kernel& kernel, const cl::Buffer& costs, int width, int height,
                         const cl::Buffer& labels, const cl::Buffer& boundaries,
                         const std::array<int, 3>& level_width, const std::array<int, 3>& level_height,
                         const std::array<int, 3>& level_offset, const cl::Buffer& winners) {
  kernel.setArg(0, costs);
  kernel.setArg(1, width);
  kernel.setArg(2, height);
  kernel.setArg(3, labels);
  kernel.setArg(4, boundaries);
  kernel.setArg(5, cl_int4{{level_width[0], level_width[1], level_width[2], 0}});
  kernel.setArg(6, cl_int4{{level_height[0], level_height[1], level_height[2], 0}});
  kernel.setArg(7, cl_int4{{level_offset[0], level_offset[1], level_offset[2], 0}});
  kernel.setArg(9, winners);
}

cl::NDRange DomainGlobalSize(int width, int height) {
  return cl::NDRange(RoundUp((width + 1) / 2, kDomainTile), height);
}

cl::NDRange DomainLocalSize() { return cl::NDRange(kDomainTile, 1); }

struct PatchMatch::Impl {
  PatchMatchOptions options;
  ocl::ClContext context;
  uint64_t peak_bytes = 0;

  Impl(const DeviceInfo& device, const PatchMatchOptions& opts) : options(opts), context(device) {}
};

PatchMatch::PatchMatch(const DeviceInfo& device, const PatchMatchOptions& options)
    : impl_(std::make_unique<Impl>(device, options)) {
  options.Check();
}

PatchMatch::~PatchMatch() = default;

const DeviceInfo& PatchMatch::device() const { return impl_->context.info(); }
uint64_t PatchMatch::peak_device_bytes() const { return impl_->peak_bytes; }

PatchMatchPassShape PatchMatchPassShape::For(int width, int height,
                                             const std::vector<std::array<int, 2>>& sources,
                                             int pass, const PatchMatchOptions& options) {
  PatchMatchPassShape shape;
  shape.width = width;
  shape.height = height;
  shape.sources = sources;
  shape.geometric = pass > 0;
  shape.use_init = pass > 0;
  shape.em_step = pass > 0 && options.em == "on";
  shape.laplacians = options.weight_pc > 0 || shape.em_step;
  return shape;
}

PatchMatchBuffers PatchMatchBuffers::For(const PatchMatchPassShape& shape,
                                         const PatchMatchOptions& options) {
  const uint64_t n = static_cast<uint64_t>(shape.width) * shape.height;
  const uint64_t num_sources = shape.sources.size();
  const int levels = options.cost_scales;
  uint64_t image_floats = PyramidFloats(shape.width, shape.height, levels);
  uint64_t depth_floats = 0;
  for (const auto& size : shape.sources) {
    image_floats += PyramidFloats(size[0], size[1], levels);
    if (shape.geometric) depth_floats += static_cast<uint64_t>(size[0]) * size[1];
  }
  const int boundary_levels = BoundaryLevels(options);
  const uint64_t label_count =
      boundary_levels > 0
          ? PyramidFloats(shape.width, shape.height, std::max(boundary_levels, options.prop_scales))
          : 1;
  // + 1: the finite tail float that keeps SampleBilinear8's paired right-neighbour read of the
  // last pixel inside the buffer (kernels/common.cl).
  image_floats += 1;
  PatchMatchBuffers b;
  b.images = image_floats * sizeof(float);
  b.params = num_sources * kSourceParamStride * sizeof(float);
  b.info = (1 + num_sources) * kViewInfoStride * sizeof(int);
  b.depths = std::max<uint64_t>(depth_floats, 1) * sizeof(float);
  b.laplacians = (shape.laplacians ? image_floats : 1) * sizeof(float);
  b.planes = n * sizeof(cl_float4);
  b.costs = n * sizeof(float);
  b.selected = n * sizeof(cl_uint);
  b.evals = n * sizeof(cl_uint);
  b.winners = 8 * n * sizeof(cl_int);
  b.labels = label_count * sizeof(cl_ushort);
  b.boundaries = label_count * sizeof(cl_uchar4);
  b.init_depth = (shape.use_init ? n : 1) * sizeof(float);
  b.init_normal = (shape.use_init ? 3 * n : 3) * sizeof(float);
  b.out_depth = n * sizeof(float);
  b.out_normal = 3 * n * sizeof(float);
  b.out_cost = n * sizeof(float);
  b.terms = shape.em_step ? 3 * n * sizeof(float) : 0;
  return b;
}

uint64_t PatchMatchBuffers::Total() const {
  return images + params + info + depths + laplacians + planes + costs + selected + evals +
         winners + labels + boundaries + init_depth + init_normal + out_depth + out_normal +
         out_cost + terms;
}

uint64_t PatchMatchBuffers::Largest() const {
  return std::max({images, params, info, depths, laplacians, planes, costs, selected, evals,
                   winners, labels, boundaries, init_depth, init_normal, out_depth, out_normal,
                   out_cost, terms});
}

std::string PatchMatchBuffers::Describe() const {
  const auto mib = [](uint64_t bytes) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.1f", static_cast<double>(bytes) / (1024.0 * 1024.0));
    return std::string(text);
  };
  std::string text = "image pyramids " + mib(images);
  if (laplacians > sizeof(float)) text += ", Laplacians " + mib(laplacians);
  text += ", hypotheses and costs " + mib(planes + costs + selected + evals + winners);
  if (depths > sizeof(float)) text += ", source depth maps " + mib(depths);
  if (init_depth > sizeof(float)) text += ", previous pass " + mib(init_depth + init_normal);
  if (labels > sizeof(cl_ushort)) text += ", labels and boundaries " + mib(labels + boundaries);
  text += ", outputs " + mib(out_depth + out_normal + out_cost);
  if (terms > 0) text += ", EM terms " + mib(terms);
  return text + " MiB";
}

uint64_t PatchMatch::EstimateDeviceBytes(int width, int height, int num_sources,
                                         const PatchMatchOptions& options) {
  const std::vector<std::array<int, 2>> sources(num_sources, {width, height});
  return PatchMatchBuffers::For(PatchMatchPassShape::For(width, height, sources, 1, options), options)
      .Total();
}

double CostFlopsPerEvaluation(const PatchMatchOptions& options) {
  const int per_axis = (2 * options.window_radius) / options.window_step + 1;
  const int lanes = (per_axis * per_axis + 7) / 8 * 8;
  return options.cost_scales * (40.0 * lanes + 90.0);
}

PatchMatchOutput PatchMatch::Run(const PatchMatchInput& in) {
  const auto start = std::chrono::steady_clock::now();
  const PatchMatchOptions& opt = impl_->options;
  ocl::ClContext& ctx = impl_->context;
  ctx.TakeKernelTimes();  // the per-kernel times of out.kernels are this pass's alone
  const int S = static_cast<int>(in.sources.size());
  const std::string view = "view " + std::to_string(in.view_id);
  Require(S >= 1 && S <= 32, view + ": " + std::to_string(S) +
                                 " source views; PatchMatch needs 1 to 32 (--max_src_images)");
  Require(in.depth_min > 0 && in.depth_max > in.depth_min,
          view + ": invalid depth range [" + std::to_string(in.depth_min) + ", " +
              std::to_string(in.depth_max) + "] (set --depth_min/--depth_max)");
  const int W = in.ref.camera.width, H = in.ref.camera.height;
  const size_t N = static_cast<size_t>(W) * H;
  const int levels = opt.cost_scales;
  const int boundary_levels = BoundaryLevels(opt);

  // Image pyramids of the reference and the sources, back to back, and the view table.
  std::vector<int> info(static_cast<size_t>(1 + S) * kViewInfoStride, 0);
  std::vector<float> images;
  std::vector<float> params(static_cast<size_t>(S) * kSourceParamStride, 0.0f);
  size_t depth_floats = 0;
  for (int v = 0; v <= S; ++v) {
    const PatchMatchView& pv = v == 0 ? in.ref : in.sources[v - 1];
    const Pyramid pyramid = BuildPyramid(pv.gray, pv.camera.width, pv.camera.height, levels);
    for (int l = 0; l < levels; ++l) {
      info[v * kViewInfoStride + 3 * l + 0] = pyramid.levels[l].width;
      info[v * kViewInfoStride + 3 * l + 1] = pyramid.levels[l].height;
      info[v * kViewInfoStride + 3 * l + 2] = static_cast<int>(images.size() + pyramid.levels[l].offset);
    }
    images.insert(images.end(), pyramid.data.begin(), pyramid.data.end());
    if (v == 0) continue;
    const auto p = PackSourceParams(in.ref.camera, pv.camera);
    std::copy(p.begin(), p.end(), params.begin() + static_cast<size_t>(v - 1) * kSourceParamStride);
    info[v * kViewInfoStride + kViewInfoExtra] = static_cast<int>(depth_floats);
    if (in.geometric) depth_floats += static_cast<size_t>(pv.camera.width) * pv.camera.height;
  }
  // SampleBilinear8 reads the right-hand neighbour pair with one load even at a level's last
  // column (weighted by exactly 0 there); this finite tail keeps that read inside the buffer.
  images.push_back(0.0f);
  // Level-0 Laplacians for C_pc, at the same offsets as the images (other levels unused).
  std::vector<float> laplacians(images.size(), 0.0f);
  float w_ms = in.weights[0] >= 0 ? in.weights[0] : opt.weight_ms;
  float w_rp = in.weights[1] >= 0 ? in.weights[1] : opt.weight_rp;
  float w_pc = in.weights[2] >= 0 ? in.weights[2] : opt.weight_pc;
  const bool m_step = in.em_pixels != nullptr && in.init != nullptr && in.geometric;
  const bool need_laplacians = w_pc > 0 || m_step;
  if (need_laplacians) {
    for (int v = 0; v <= S; ++v) {
      const int w = info[v * kViewInfoStride], h = info[v * kViewInfoStride + 1];
      const float* g = images.data() + info[v * kViewInfoStride + 2];
      float* out = laplacians.data() + info[v * kViewInfoStride + 2];
      for (int y = 0; y < h; ++y) {
        const int ym = std::max(y - 1, 0), yp = std::min(y + 1, h - 1);
        for (int x = 0; x < w; ++x) {
          const int xm = std::max(x - 1, 0), xp = std::min(x + 1, w - 1);
          out[y * w + x] = g[ym * w + x] + g[yp * w + x] + g[y * w + xm] + g[y * w + xp] - 4.0f * g[y * w + x];
        }
      }
    }
  }
  std::vector<float> depths(std::max<size_t>(depth_floats, 1), 0.0f);
  if (in.geometric) {
    for (int j = 0; j < S; ++j) {
      const Camera& c = in.sources[j].camera;
      const DenseMap* d = in.sources[j].depth;
      Require(d && d->width == c.width && d->height == c.height,
              view + ": geometric pass needs the depth map of source " + std::to_string(j) +
                  " at " + std::to_string(c.width) + "x" + std::to_string(c.height));
      std::copy(d->Plane(0), d->Plane(0) + static_cast<size_t>(c.width) * c.height,
                depths.begin() + info[(j + 1) * kViewInfoStride + kViewInfoExtra]);
    }
  }
  std::vector<float> init_depth(1, 0.0f), init_normal(3, 0.0f);
  const bool use_init = in.init != nullptr;
  if (use_init) {
    Require(in.init->width == W && in.init->height == H && in.init->channels >= 4,
            view + ": previous-pass map has the wrong size");
    init_depth.assign(in.init->Plane(0), in.init->Plane(0) + N);
    init_normal.assign(in.init->Plane(1), in.init->Plane(1) + 3 * N);
  }

  // Labels of every level the boundary distances are needed at, back to back; the level-0
  // labels also serve the deformed propagation's same-instance test.
  std::vector<cl_ushort> labels(1, 0);
  std::vector<int> boundary_width(kMaxLevels, 1), boundary_height(kMaxLevels, 1), boundary_offset(kMaxLevels, 0);
  size_t boundary_count = 1;
  if (boundary_levels > 0) {
    LabelMap level0;
    if (in.labels) {
      Require(in.labels->width == W && in.labels->height == H,
              view + ": instance labels are " + std::to_string(in.labels->width) + "x" +
                  std::to_string(in.labels->height) + ", the image is " + std::to_string(W) + "x" +
                  std::to_string(H));
      level0 = *in.labels;
    } else {
      level0.width = W;
      level0.height = H;
      level0.labels.assign(N, 1);
    }
    const std::vector<LabelMap> pyramid = LabelPyramid(level0, std::max(boundary_levels, opt.prop_scales));
    labels.clear();
    for (int l = 0; l < static_cast<int>(pyramid.size()); ++l) {
      boundary_width[l] = pyramid[l].width;
      boundary_height[l] = pyramid[l].height;
      boundary_offset[l] = static_cast<int>(labels.size());
      labels.insert(labels.end(), pyramid[l].labels.begin(), pyramid[l].labels.end());
      info[kViewInfoExtra + l] = boundary_offset[l];
    }
    boundary_count = labels.size();
  }

  cl::Program& program = ctx.Program(kPatchMatchFiles, PatchMatchProgramOptions(opt, S));
  cl::Kernel init_kernel = ctx.Kernel(program, "InitHypotheses");
  cl::Kernel update_kernel = ctx.Kernel(program, "CheckerboardUpdate");
  cl::Kernel filter_kernel = ctx.Kernel(program, "CheckerboardMedianFilter");
  cl::Kernel export_kernel = ctx.Kernel(program, "ExportMaps");
  cl::Program& domain_program = ctx.Program(kDomainFiles, DomainProgramOptions(opt, ctx.info().type));
  cl::Kernel domain_kernel = ctx.Kernel(domain_program, "DomainArgmin");

  // Allocation sizes come from PatchMatchBuffers, the function the depth stage's memory
  // estimate uses; the host arrays must agree with it.
  PatchMatchPassShape shape;
  shape.width = W;
  shape.height = H;
  for (const PatchMatchView& pv : in.sources) shape.sources.push_back({pv.camera.width, pv.camera.height});
  shape.geometric = in.geometric;
  shape.use_init = use_init;
  shape.laplacians = need_laplacians;
  shape.em_step = m_step;
  const PatchMatchBuffers plan = PatchMatchBuffers::For(shape, opt);
  const auto agrees = [&](uint64_t planned, size_t actual, const char* what) {
    Require(planned == actual, view + ": internal error: the memory plan has " +
                                   std::to_string(planned) + " bytes for " + what + ", the host " +
                                   std::to_string(actual));
  };
  agrees(plan.images, images.size() * sizeof(float), "image pyramids");
  agrees(plan.params, params.size() * sizeof(float), "camera parameters");
  agrees(plan.info, info.size() * sizeof(int), "the view table");
  agrees(plan.depths, depths.size() * sizeof(float), "source depth maps");
  agrees(plan.labels, labels.size() * sizeof(cl_ushort), "instance labels");
  agrees(plan.init_depth, init_depth.size() * sizeof(float), "initial depths");
  agrees(plan.init_normal, init_normal.size() * sizeof(float), "initial normals");

  const uint64_t bytes_before = ctx.bytes_allocated();
  std::vector<std::pair<cl::Buffer, size_t>> owned;
  auto make = [&](uint64_t bytes, const std::string& what) {
    cl::Buffer b = ctx.Allocate(static_cast<size_t>(bytes), what + " of " + view);
    owned.emplace_back(b, static_cast<size_t>(bytes));
    return b;
  };
  struct ReleaseGuard {
    ocl::ClContext& ctx;
    std::vector<std::pair<cl::Buffer, size_t>>& owned;
    ~ReleaseGuard() {
      for (auto& b : owned) ctx.Release(b.second);
    }
  } guard{ctx, owned};
  cl::Buffer d_images = make(plan.images, "image pyramids");
  cl::Buffer d_params = make(plan.params, "camera parameters");
  cl::Buffer d_info = make(plan.info, "view table");
  cl::Buffer d_depths = make(plan.depths, "source depth maps");
  cl::Buffer d_laplacians = make(plan.laplacians, "Laplacian images");
  cl::Buffer d_planes = make(plan.planes, "plane hypotheses");
  cl::Buffer d_costs = make(plan.costs, "costs");
  cl::Buffer d_selected = make(plan.selected, "selected views");
  cl::Buffer d_evals = make(plan.evals, "evaluation counters");
  cl::Buffer d_winners = make(plan.winners, "domain winners");
  cl::Buffer d_labels = make(plan.labels, "instance labels");
  cl::Buffer d_boundaries = make(plan.boundaries, "boundary distances");
  cl::Buffer d_init_depth = make(plan.init_depth, "initial depths");
  cl::Buffer d_init_normal = make(plan.init_normal, "initial normals");
  cl::Buffer d_out_depth = make(plan.out_depth, "output depths");
  cl::Buffer d_out_normal = make(plan.out_normal, "output normals");
  cl::Buffer d_out_cost = make(plan.out_cost, "output costs");

  cl::CommandQueue& q = ctx.queue();
  try {
    q.enqueueWriteBuffer(d_images, CL_FALSE, 0, images.size() * sizeof(float), images.data());
    q.enqueueWriteBuffer(d_params, CL_FALSE, 0, params.size() * sizeof(float), params.data());
    q.enqueueWriteBuffer(d_info, CL_FALSE, 0, info.size() * sizeof(int), info.data());
    q.enqueueWriteBuffer(d_depths, CL_FALSE, 0, depths.size() * sizeof(float), depths.data());
    q.enqueueWriteBuffer(d_laplacians, CL_FALSE, 0, (need_laplacians ? laplacians.size() : 1) * sizeof(float), laplacians.data());
    q.enqueueWriteBuffer(d_init_depth, CL_FALSE, 0, init_depth.size() * sizeof(float), init_depth.data());
    q.enqueueWriteBuffer(d_init_normal, CL_FALSE, 0, init_normal.size() * sizeof(float), init_normal.data());
    q.enqueueWriteBuffer(d_labels, CL_FALSE, 0, labels.size() * sizeof(cl_ushort), labels.data());
    q.enqueueFillBuffer(d_evals, cl_uint(0), 0, N * sizeof(cl_uint));
    q.enqueueFillBuffer(d_boundaries, cl_uchar4{{0, 0, 0, 0}}, 0, boundary_count * sizeof(cl_uchar4));
  } catch (const cl::Error& e) {
    ctx.Fail(e, "uploading the images of " + view);
  }
  for (int l = 0; l < boundary_levels; ++l) {
    EnqueueBoundaryDistances(ctx, d_labels, d_boundaries, boundary_width[l], boundary_height[l],
                             boundary_offset[l], boundary_width[l]);
  }

  const cl_float4 K = {{static_cast<float>(in.ref.camera.fx()), static_cast<float>(in.ref.camera.fy()),
                        static_cast<float>(in.ref.camera.cx()), static_cast<float>(in.ref.camera.cy())}};
  const cl_uint seed_lo = static_cast<cl_uint>(opt.seed & 0xffffffffu);
  const cl_uint seed_hi = static_cast<cl_uint>(opt.seed >> 32);
  const cl_int geometric = in.geometric ? 1 : 0;
  // Arguments 0..15 of every PatchMatch kernel (PROBLEM_ARGS in kernels/problem.cl).
  auto set_problem_args = [&](cl::Kernel& k) {
    k.setArg(0, d_images);
    k.setArg(1, W);
    k.setArg(2, H);
    k.setArg(3, K);
    k.setArg(4, d_params);
    k.setArg(5, d_info);
    k.setArg(6, d_boundaries);
    k.setArg(7, d_depths);
    k.setArg(8, d_laplacians);
    k.setArg(9, geometric);
    k.setArg(10, w_ms);
    k.setArg(11, w_rp);
    k.setArg(12, w_pc);
    k.setArg(13, opt.geom_max_cost);
    k.setArg(14, static_cast<float>(in.depth_min));
    k.setArg(15, static_cast<float>(in.depth_max));
  };
  constexpr int kFirst = 16;  // first kernel-specific argument

  const cl::NDRange local(16, 4);
  const cl::NDRange full(RoundUp(W, 16), RoundUp(H, 4));
  const cl::NDRange half(RoundUp((W + 1) / 2, 16), RoundUp(H, 4));

  set_problem_args(init_kernel);
  init_kernel.setArg(kFirst + 0, d_planes);
  init_kernel.setArg(kFirst + 1, d_costs);
  init_kernel.setArg(kFirst + 2, d_selected);
  init_kernel.setArg(kFirst + 3, d_evals);
  init_kernel.setArg(kFirst + 4, d_init_depth);
  init_kernel.setArg(kFirst + 5, d_init_normal);
  init_kernel.setArg(kFirst + 6, cl_int(use_init ? 1 : 0));
  init_kernel.setArg(kFirst + 7, cl_uint(RngIteration(in.pass, 0, 0) - 1u));
  init_kernel.setArg(kFirst + 8, seed_lo);
  init_kernel.setArg(kFirst + 9, seed_hi);
  init_kernel.setArg(kFirst + 10, cl_uint(in.view_id));
  ctx.Launch(init_kernel, full, local);

  PatchMatchOutput out;
  if (m_step) {
    // M-step on the previous pass's hypotheses (now loaded into d_planes by the init kernel).
    cl::Kernel terms_kernel = ctx.Kernel(program, "ExportCostTerms");
    cl::Buffer d_terms = make(plan.terms, "cost terms");
    set_problem_args(terms_kernel);
    terms_kernel.setArg(kFirst + 0, d_planes);
    terms_kernel.setArg(kFirst + 1, d_selected);
    terms_kernel.setArg(kFirst + 2, d_terms);
    ctx.Launch(terms_kernel, full, local);
    std::vector<float> terms(3 * N);
    try {
      q.enqueueReadBuffer(d_terms, CL_TRUE, 0, 3 * N * sizeof(float), terms.data());
    } catch (const cl::Error& e) {
      ctx.Fail(e, "reading the cost terms of " + view);
    }
    CostTerms samples;
    for (const Eigen::Vector2i& p : *in.em_pixels) {
      if (p.x() < 0 || p.x() >= W || p.y() < 0 || p.y() >= H) continue;
      const size_t i = static_cast<size_t>(p.y()) * W + p.x();
      samples.ms.push_back(terms[i]);
      samples.rp.push_back(terms[N + i]);
      samples.pc.push_back(terms[2 * N + i]);
    }
    EmOptions em;
    em.eta = opt.em_eta;
    EmWeights previous;
    previous.w_ms = w_ms;
    previous.w_rp = w_rp;
    previous.w_pc = w_pc;
    const EmWeights solved = SolveWeights(samples, previous, em, &out.em_log);
    w_ms = solved.w_ms;
    w_rp = solved.w_rp;
    w_pc = solved.w_pc;
    set_problem_args(init_kernel);  // rescore the loaded hypotheses with the new weights
    ctx.Launch(init_kernel, full, local);
  }
  out.weights = {w_ms, w_rp, w_pc};

  SetDomainKernelArgs(domain_kernel, d_costs, W, H, d_labels, d_boundaries,
                      {boundary_width[0], boundary_width[1], boundary_width[2]},
                      {boundary_height[0], boundary_height[1], boundary_height[2]},
                      {boundary_offset[0], boundary_offset[1], boundary_offset[2]}, d_winners);
  const cl::NDRange domain_global = DomainGlobalSize(W, H);
  const cl::NDRange domain_local = DomainLocalSize();

  const int iterations = in.geometric ? opt.num_geom_iterations : opt.num_iterations;
  set_problem_args(update_kernel);
  update_kernel.setArg(kFirst + 0, d_planes);
  update_kernel.setArg(kFirst + 1, d_costs);
  update_kernel.setArg(kFirst + 2, d_selected);
  update_kernel.setArg(kFirst + 3, d_evals);
  update_kernel.setArg(kFirst + 4, d_winners);
  for (int it = 0; it < iterations; ++it) {
    for (int color = 0; color < 2; ++color) {
      domain_kernel.setArg(8, cl_int(color));
      ctx.Launch(domain_kernel, domain_global, domain_local);
      update_kernel.setArg(kFirst + 5, cl_int(color));
      update_kernel.setArg(kFirst + 6, cl_int(it));
      update_kernel.setArg(kFirst + 7, cl_uint(RngIteration(in.pass, it, color)));
      update_kernel.setArg(kFirst + 8, seed_lo);
      update_kernel.setArg(kFirst + 9, seed_hi);
      update_kernel.setArg(kFirst + 10, cl_uint(in.view_id));
      ctx.Launch(update_kernel, half, local);
    }
  }

  if (opt.filter) {
    filter_kernel.setArg(0, W);
    filter_kernel.setArg(1, H);
    filter_kernel.setArg(2, K);
    filter_kernel.setArg(3, d_planes);
    filter_kernel.setArg(4, d_costs);
    filter_kernel.setArg(5, opt.filter_min_cost);
    for (int color = 0; color < 2; ++color) {
      filter_kernel.setArg(6, cl_int(color));
      ctx.Launch(filter_kernel, half, local);
    }
  }

  export_kernel.setArg(0, W);
  export_kernel.setArg(1, H);
  export_kernel.setArg(2, K);
  export_kernel.setArg(3, d_planes);
  export_kernel.setArg(4, d_costs);
  export_kernel.setArg(5, d_out_depth);
  export_kernel.setArg(6, d_out_normal);
  export_kernel.setArg(7, d_out_cost);
  ctx.Launch(export_kernel, full, local);

  out.depth = DenseMap(W, H, 1);
  out.normal = DenseMap(W, H, 3);
  out.cost = DenseMap(W, H, 1);
  std::vector<cl_uint> evals(N);
  try {
    q.enqueueReadBuffer(d_out_depth, CL_FALSE, 0, N * sizeof(float), out.depth.data.data());
    q.enqueueReadBuffer(d_out_normal, CL_FALSE, 0, 3 * N * sizeof(float), out.normal.data.data());
    q.enqueueReadBuffer(d_out_cost, CL_FALSE, 0, N * sizeof(float), out.cost.data.data());
    q.enqueueReadBuffer(d_evals, CL_TRUE, 0, N * sizeof(cl_uint), evals.data());
  } catch (const cl::Error& e) {
    ctx.Fail(e, "reading back the maps of " + view);
  }
  out.evaluations = std::accumulate(evals.begin(), evals.end(), 0.0);
  for (const auto& [name, t] : ctx.TakeKernelTimes()) out.kernels[name] = {t.launches, t.seconds};
  // Everything this pass holds is still allocated here (released by the guard on return).
  out.device_bytes = ctx.bytes_allocated() - bytes_before;
  impl_->peak_bytes = std::max(impl_->peak_bytes, ctx.peak_bytes_allocated());
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace sdmvs
