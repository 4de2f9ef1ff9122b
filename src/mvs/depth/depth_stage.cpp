// The depth stage: pass by pass (photometric, then geometric passes), view by view, with
// resume. Pass p of a view reads only pass p-1 outputs of its sources, so the result does not
// depend on the order views are processed in, nor on sharding with --views, nor on which rank
// of an MPI job computes which view: the Cluster hands the views of a pass out and returns when
// all of them are written.
#include "sdmvs/mvs/depth/depth_stage.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <nlohmann/json.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/core/image.h"
#include "sdmvs/dist/cluster.h"
#include "sdmvs/io/dense_map_io.h"
#include "mvs/depth/pass_inputs.h"
#include "mvs/depth/pass_records.h"
#include "mvs/reference/patch_match_reference.h"
#include "sdmvs/mvs/depth/patch_match.h"
#include "sdmvs/mvs/prior/planar_prior.h"
#include "sdmvs/mvs/depth/source_agreement.h"
#include "sdmvs/util/atomic_file.h"
#include "sdmvs/util/byte_size.h"
#include "sdmvs/util/process_memory.h"
#include "sdmvs/util/progress.h"

namespace fs = std::filesystem;

namespace sdmvs {

namespace {

// Planar prior: first-run pixels at or above this cost start the run with the prior from the
// prior plane instead (kernels/problem.cl PRIOR_FLAT_COST: what a flat window costs there; a
// poorer hypothesis is no better than a guess).
constexpr float kPriorInitMinCost = 0.8f;

DenseMap PackPassMaps(const PatchMatchOutput& out) {
  const int W = out.depth.width, H = out.depth.height;
  const size_t N = static_cast<size_t>(W) * H;
  DenseMap map(W, H, 5);
  std::copy(out.depth.data.begin(), out.depth.data.end(), map.Plane(0));
  std::copy(out.normal.data.begin(), out.normal.data.end(), map.Plane(1));
  std::copy(out.cost.data.begin(), out.cost.data.end(), map.Plane(4));
  (void)N;
  return map;
}

// The pixels a user map shows: cost at most max_cost, or (geometric maps) at least
// rescue_min sources agreeing (`agreeing`: CountAgreeingSources, empty = none), and a finite
// depth inside the problem's range.
bool Written(const PatchMatchOutput& out, size_t i, const Problem& problem, float max_cost,
             const std::vector<uint8_t>& agreeing, int rescue_min) {
  const float d = out.depth.data[i];
  const bool confirmed = out.cost.data[i] <= max_cost ||
                         (!agreeing.empty() && rescue_min > 0 && agreeing[i] >= rescue_min);
  return confirmed && d >= problem.depth_min && d <= problem.depth_max && std::isfinite(d);
}

// COLMAP-facing maps: depth 0 (and normal 0) where Written is false.
void WriteUserMaps(const Workspace& ws, int view, const std::string& kind,
                   const PatchMatchOutput& out, const Problem& problem, float max_cost,
                   const std::vector<uint8_t>& agreeing = {}, int rescue_min = 0) {
  DenseMap depth = out.depth, normal = out.normal;
  const size_t N = depth.data.size();
  for (size_t i = 0; i < N; ++i) {
    const bool valid = Written(out, i, problem, max_cost, agreeing, rescue_min);
    if (!valid) {
      depth.data[i] = 0.0f;
      for (int c = 0; c < 3; ++c) normal.data[c * N + i] = 0.0f;
    }
  }
  WriteDenseMap(ws.DepthMapPath(view, kind), depth);
  WriteDenseMap(ws.NormalMapPath(view, kind), normal);
  WriteDenseMap(ws.CostMapPath(view, kind), out.cost);
}

std::string PreviewPath(const Workspace& ws, int view) {
  return (fs::path(ws.output_root) / "stereo" / "previews" / (ws.model.views[view].name + ".depth.png")).string();
}

void WriteDepthPreview(const Workspace& ws, int view, const PatchMatchOutput& out,
                       const Problem& problem, float max_cost, const std::vector<uint8_t>& agreeing,
                       int rescue_min) {
  const int W = out.depth.width, H = out.depth.height;
  cv::Mat gray(H, W, CV_8UC1);
  cv::Mat invalid(H, W, CV_8UC1);
  const double range = problem.depth_max - problem.depth_min;
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const float d = out.depth.At(x, y);
      const bool valid = Written(out, static_cast<size_t>(y) * W + x, problem, max_cost, agreeing, rescue_min);
      gray.at<uint8_t>(y, x) = valid ? static_cast<uint8_t>(255.0 * (d - problem.depth_min) / range) : 0;
      invalid.at<uint8_t>(y, x) = valid ? 0 : 255;
    }
  }
  cv::Mat colour;
  cv::applyColorMap(gray, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), invalid);
  std::vector<uint8_t> png;
  if (!cv::imencode(".png", colour, png)) return;
  WriteFileAtomically(PreviewPath(ws, view), [&](std::ostream& os) {
    os.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
}

bool UserMapsValid(const Workspace& ws, int view, const std::string& kind, const Camera& c) {
  return IsValidDenseMap(ws.DepthMapPath(view, kind), c.width, c.height, 1) &&
         IsValidDenseMap(ws.NormalMapPath(view, kind), c.width, c.height, 3) &&
         IsValidDenseMap(ws.CostMapPath(view, kind), c.width, c.height, 1);
}

// The user-facing maps pass `pass` writes: photometric (the last photometric pass), geometric
// (the last pass, when it is geometric).
std::vector<std::string> WrittenMapKinds(int pass, const PatchMatchOptions& options) {
  std::vector<std::string> kinds;
  if (pass == options.NumPhotometricPasses() - 1) kinds.push_back("photometric");
  if (pass == options.num_geom_passes && options.IsGeometricPass(pass)) kinds.push_back("geometric");
  return kinds;
}

// A pass is done when its intermediate file and the maps it makes exist, are complete and have
// the pass's size (PassCamera), and its digest record (written last) and the records of the
// user-facing maps it wrote equal what this run would write (`expected`). (The preview is
// written before the intermediate file too, but a missing preview alone is no reason to
// recompute a pass.) *why, when not null, says what is missing or differs.
bool PassDone(const Workspace& ws, int view, int pass, const PatchMatchOptions& options,
              const DigestRecord& expected, std::string* why = nullptr) {
  const auto fail = [&](const std::string& reason) {
    if (why != nullptr) *why = reason;
    return false;
  };
  const Camera c = PassCamera(ws, view, pass, options);
  if (!IsValidDenseMap(IntermediateMapPath(ws, view, pass), c.width, c.height, 5)) return fail("");
  // The later passes need the prior the photometric pass wrote before its maps.
  const Camera c0 = PassCamera(ws, view, 0, options);
  if (options.planar_prior && !IsValidDenseMap(PriorMapPath(ws, view), c0.width, c0.height, 4)) return fail("");
  if (pass == options.NumPhotometricPasses() - 1 && !UserMapsValid(ws, view, "photometric", c)) {
    return fail("");
  }
  const int last_pass = options.num_geom_passes;
  if (pass == last_pass && options.IsGeometricPass(pass) && !UserMapsValid(ws, view, "geometric", c)) {
    return fail("");
  }
  std::string difference;
  if (!DigestMatches(IntermediateMapPath(ws, view, pass), expected, &difference)) return fail(difference);
  for (const std::string& kind : WrittenMapKinds(pass, options)) {
    if (!DigestMatches(ws.MapsRecordName(view, kind), expected, &difference)) {
      return fail(kind + " maps: " + difference);
    }
  }
  return true;
}

// The view passes still to do, in the order the stage runs them.
std::vector<std::pair<int, int>> PendingPasses(const Workspace& ws, int begin, int end,
                                               const PatchMatchOptions& options,
                                               const DepthStageOptions& stage,
                                               const PassRecords& records) {
  std::vector<std::pair<int, int>> pending;
  for (int pass = 0; pass <= options.num_geom_passes; ++pass) {
    for (int view = begin; view < end; ++view) {
      if (stage.overwrite || !PassDone(ws, view, pass, options, records.Get(view, pass))) {
        pending.emplace_back(view, pass);
      }
    }
  }
  return pending;
}

// Camera sizes as --max_image_size `side_cap` would make them from the current ones (0 = as
// they are). Rounded up by a pixel so that a suggested size errs on the safe side.
std::array<int, 2> CappedSize(const Camera& camera, int side_cap) {
  const int longest = std::max(camera.width, camera.height);
  if (side_cap <= 0 || longest <= side_cap) return {camera.width, camera.height};
  const double scale = static_cast<double>(side_cap) / longest;
  return {std::min(camera.width, static_cast<int>(std::ceil(camera.width * scale)) + 1),
          std::min(camera.height, static_cast<int>(std::ceil(camera.height * scale)) + 1)};
}

struct PassBytes {
  uint64_t total = 0;
  uint64_t largest = 0;
  int view = -1;
  int pass = 0;
  PatchMatchBuffers buffers;
};

// The largest pass of `pending` with images capped at `side_cap` pixels and at most `src_cap`
// sources (0 = no cap), straight from PatchMatchBuffers, the sizes PatchMatch allocates.
PassBytes LargestPass(const Workspace& ws, const PatchMatchOptions& options,
                      const std::vector<std::pair<int, int>>& pending, int side_cap, int src_cap,
                      const DeviceMemoryBudget& budget) {
  PassBytes result;
  for (const auto& [view, pass] : pending) {
    const std::vector<int>& srcs = ws.problems[view].srcs;
    if (srcs.empty()) continue;
    const size_t count = src_cap > 0 ? std::min<size_t>(srcs.size(), src_cap) : srcs.size();
    std::vector<std::array<int, 2>> sources;
    const auto size = [&](int v) {
      const std::array<int, 2> capped = CappedSize(ws.model.views[v].camera, side_cap);
      return PassSize(capped[0], capped[1], pass, options);
    };
    for (size_t k = 0; k < count; ++k) sources.push_back(size(srcs[k]));
    const std::array<int, 2> ref = size(view);
    const PatchMatchOptions pass_options = options.ForPass(options.IsGeometricPass(pass));
    const PatchMatchBuffers buffers = PatchMatchBuffers::For(
        PatchMatchPassShape::For(ref[0], ref[1], sources, pass, pass_options, budget), pass_options);
    result.largest = std::max(result.largest, buffers.Largest());
    if (buffers.Total() > result.total) {
      result.total = buffers.Total();
      result.view = view;
      result.pass = pass;
      result.buffers = buffers;
    }
  }
  return result;
}

// Passes are named by kind; with photometric_scale > 1 the first two are "photometric (coarse)"
// and "photometric", and the geometric ones keep their index (pass 2 = "geometric 2").
std::string PassLabel(int pass, const PatchMatchOptions& options) {
  if (options.IsGeometricPass(pass)) return "geometric " + std::to_string(pass);
  return pass == 0 && options.PhotometricScale() > 1 ? "photometric (coarse)" : "photometric";
}

std::string PassName(int pass, const PatchMatchOptions& options) {
  const std::string label = PassLabel(pass, options);
  const size_t space = label.find(' ');
  return space == std::string::npos ? label + " pass" : label.substr(0, space) + " pass" + label.substr(space);
}

// What a rank sends rank 0 about one computed view pass.
struct ViewPassResult {
  int view = 0;
  int pass = 0;
  int rank = 0;
  double seconds = 0;
  double evaluations = 0;
  double samples = 0;
  uint64_t peak_device_bytes = 0;  // of the rank's PatchMatch so far
  std::array<float, 3> weights = {0, 0, 0};
  std::string em_log;
  std::map<std::string, KernelStats> kernels;  // device time per kernel

  std::string Encode() const {
    nlohmann::json json = {{"view", view}, {"pass", pass}, {"seconds", seconds},
                           {"evaluations", evaluations}, {"samples", samples},
                           {"peak", peak_device_bytes},
                           {"weights", weights}, {"em", em_log}};
    json["kernels"] = nlohmann::json::object();
    for (const auto& [name, k] : kernels) json["kernels"][name] = {k.launches, k.seconds};
    return json.dump();
  }
  static ViewPassResult Decode(const std::string& text, int rank) {
    const nlohmann::json json = nlohmann::json::parse(text);
    ViewPassResult r;
    r.view = json.at("view").get<int>();
    r.pass = json.at("pass").get<int>();
    r.rank = rank;
    r.seconds = json.at("seconds").get<double>();
    r.evaluations = json.at("evaluations").get<double>();
    r.samples = json.at("samples").get<double>();
    r.peak_device_bytes = json.at("peak").get<uint64_t>();
    r.weights = json.at("weights").get<std::array<float, 3>>();
    r.em_log = json.at("em").get<std::string>();
    for (const auto& [name, k] : json.at("kernels").items()) {
      r.kernels[name] = {k.at(0).get<int64_t>(), k.at(1).get<double>()};
    }
    return r;
  }
};

// Everything one rank keeps between the view passes it computes: the inputs' caches and the
// device (an OpenCL PatchMatch, or the scalar reference for --device reference).
class ViewPassRunner {
 public:
  ViewPassRunner(const Workspace& ws, const PatchMatchOptions& options,
                 const DepthStageOptions& stage, const std::string& device_spec,
                 const DeviceInfo& device, const PassRecords& records)
      : ws_(ws), options_(options), stage_(stage), use_reference_(IsReferenceDevice(device_spec)),
        device_(device), records_(records), inputs_(ws, options, stage.segmentation) {}

  // A new pass: the previous pass's maps are read afresh (they were all written by now).
  void StartPass(int pass) { inputs_.StartPass(pass); }

  ViewPassResult Run(int view, int pass) {
    const int last_pass = options_.num_geom_passes;
    if (pass > 0) CheckPreviousPass(view, pass - 1);
    // The records go first and come back last: a pass interrupted in between has none, so it
    // is never taken for done beside maps of another run.
    const std::string commit = IntermediateMapPath(ws_, view, pass);
    const std::vector<std::string> kinds = WrittenMapKinds(pass, options_);
    RemoveDigestRecord(commit);
    for (const std::string& kind : kinds) RemoveDigestRecord(ws_.MapsRecordName(view, kind));
    // Created on first use: a fully resumed run (or an idle rank) needs no device.
    if (use_reference_ && !reference_) {
      reference_ = std::make_unique<reference::PatchMatchReference>(options_);
    } else if (!use_reference_ && !patch_match_) {
      patch_match_ = std::make_unique<PatchMatch>(device_, options_, stage_.DeviceBudget(device_));
    }
    const Problem& problem = ws_.problems[view];
    PatchMatchInput in = inputs_.Input(view, pass);
    const auto run = [&](const PatchMatchInput& input) {
      return use_reference_ ? reference_->Run(input) : patch_match_->Run(input);
    };
    PatchMatchOutput out;
    if (options_.planar_prior && pass == 0) {
      // ACMP: a plain photometric run, the prior from its reliable pixels, then the run with
      // the prior starting from the first run's hypotheses (the prior plane where those are
      // poor). The prior depends only on this view's first run, and is written before the
      // pass's commit record, so a resumed stage finds it for the geometric passes.
      const PatchMatchOutput first = run(in);
      PlanarPrior prior = BuildPlanarPrior(first, in.ref.camera, PlanarPriorOptions(), in.labels);
      WriteDenseMap(PriorMapPath(ws_, view), prior.map);
      const DenseMap init = PriorInitialisedMaps(PackPassMaps(first), prior, kPriorInitMinCost);
      in.init = &init;
      in.prior = &prior.map;
      out = run(in);
      out.seconds += first.seconds;
      out.evaluations += first.evaluations;
      out.samples += first.samples;
      for (const auto& [name, k] : first.kernels) {
        out.kernels[name].launches += k.launches;
        out.kernels[name].seconds += k.seconds;
      }
    } else {
      out = run(in);
    }
    if (pass == options_.NumPhotometricPasses() - 1) {
      WriteUserMaps(ws_, view, "photometric", out, problem, options_.max_output_cost);
    }
    if (pass == last_pass) {
      std::vector<uint8_t> agreeing;
      if (options_.IsGeometricPass(pass)) {
        // The sources' latest maps (this pass's input) confirm depths the cost cannot.
        if (options_.rescue_min_agreeing > 0) {
          agreeing = CountAgreeingSources(out.depth, in.ref.camera, in.sources,
                                          options_.agree_max_reproj_error, options_.agree_max_depth_diff);
        }
        WriteUserMaps(ws_, view, "geometric", out, problem, options_.max_output_cost, agreeing,
                      options_.rescue_min_agreeing);
      }
      if (stage_.write_previews) {
        WriteDepthPreview(ws_, view, out, problem, options_.max_output_cost, agreeing,
                          options_.rescue_min_agreeing);
      }
    }
    WriteDenseMap(commit, PackPassMaps(out));
    const DigestRecord& record = records_.Get(view, pass);
    for (const std::string& kind : kinds) WriteDigestRecord(ws_.MapsRecordName(view, kind), record);
    WriteDigestRecord(commit, record);  // the commit record

    ViewPassResult result;
    result.view = view;
    result.pass = pass;
    result.seconds = out.seconds;
    result.evaluations = out.evaluations;
    result.samples = out.samples;
    result.peak_device_bytes = patch_match_ ? patch_match_->peak_device_bytes() : 0;
    result.weights = out.weights;
    result.em_log = out.em_log;
    result.kernels = out.kernels;
    return result;
  }

 private:
  const Workspace& ws_;
  const PatchMatchOptions& options_;
  const DepthStageOptions& stage_;
  // With --views, the previous pass of a source may come from another shard: it must be the
  // pass this run would have computed, else this pass would mix two runs' maps.
  void CheckPreviousPass(int view, int pass) const {
    std::vector<int> inputs = {view};
    inputs.insert(inputs.end(), ws_.problems[view].srcs.begin(), ws_.problems[view].srcs.end());
    for (int v : inputs) {
      const std::string path = IntermediateMapPath(ws_, v, pass);
      std::string why;
      if (std::filesystem::exists(path) && !DigestMatches(path, records_.Get(v, pass), &why)) {
        throw Error("view '" + ws_.model.views[v].name + "': its pass-" + std::to_string(pass) +
                    " maps (" + path + ") come from other inputs or options (" + why +
                    "); when sharding with --views, every shard must finish the earlier pass "
                    "with the same options first (or rerun it with --overwrite)");
      }
    }
  }

  const bool use_reference_;
  DeviceInfo device_;
  const PassRecords& records_;
  PassInputs inputs_;
  std::unique_ptr<PatchMatch> patch_match_;
  std::unique_ptr<reference::PatchMatchReference> reference_;
};

}  // namespace

bool IsReferenceDevice(const std::string& spec) { return spec == reference::kReferenceDeviceName; }

DeviceInfo SelectDepthDevice(const std::string& spec) {
  if (!IsReferenceDevice(spec)) return SelectDevice(spec);
  DeviceInfo host;
  host.name = reference::kReferenceDeviceName;
  host.type = "cpu";
  const long pages = sysconf(_SC_PHYS_PAGES), page_size = sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page_size > 0) {
    host.global_memory = static_cast<uint64_t>(pages) * static_cast<uint64_t>(page_size);
  }
  host.max_allocation = host.global_memory;
  host.compute_units = 1;
  return host;
}

std::string DescribeDepthDevice(const std::string& spec) {
  return IsReferenceDevice(spec) ? reference::DescribeReferenceDevice()
                                 : SelectDevice(spec).Describe();
}

void DepthStageOptions::Check() const {
  Require(!device.empty(),
          "--device must not be empty (auto | cpu | gpu | <platform>:<device> | reference)");
  if (max_device_memory != "auto") {
    Require(ParseByteSize(max_device_memory, "--max_device_memory") > 0,
            "--max_device_memory '" + max_device_memory + "': must be positive (or auto)");
  }
  Require(view_begin >= 0, "--views: the first view must be >= 0, got " + std::to_string(view_begin));
  Require(view_end == -1 || view_end > view_begin,
          "--views " + std::to_string(view_begin) + ":" + std::to_string(view_end) + ": the range is empty");
  segmentation.Check();
}

void DepthStageOptions::Print() const {
  DepthStageOptions copy = *this;
  VisitDepthStageOptions(copy, [](const char* name, const auto& value, const char*) {
    std::cout << "  " << name << " = ";
    if constexpr (std::is_same_v<std::decay_t<decltype(value)>, bool>) {
      std::cout << (value ? "true" : "false");
    } else {
      std::cout << value;
    }
    std::cout << "\n";
  });
}

uint64_t DepthStageOptions::DeviceMemoryLimit(const DeviceInfo& info) const {
  if (max_device_memory == "auto") return info.global_memory;
  return ParseByteSize(max_device_memory, "--max_device_memory");
}

DeviceMemoryBudget DepthStageOptions::DeviceBudget(const DeviceInfo& info) const {
  DeviceMemoryBudget budget;
  budget.total = DeviceMemoryLimit(info);
  budget.largest_buffer = info.max_allocation > 0 ? info.max_allocation : budget.total;
  return budget;
}

std::string DepthStageMemory::Describe() const {
  if (passes == 0) return "nothing to compute (every view pass is done)";
  return "device up to " + FormatBytes(device_bytes) + " per view pass (largest: '" + view + "', " +
         pass_name + ": " + breakdown + "), largest buffer " + FormatBytes(largest_buffer) +
         "; host " + FormatBytes(host_bytes) + " for the depth stage";
}

DepthStageMemory EstimateDepthStageMemory(const Workspace& ws, const PatchMatchOptions& requested,
                                          const DepthStageOptions& stage,
                                          const DeviceMemoryBudget& budget) {
  const PatchMatchOptions options =
      ResolvePhotometricScale(ws.model, ResolveDeformedOffset(ws, requested, stage.segmentation));
  const int num_views = static_cast<int>(ws.model.views.size());
  const int begin = std::max(0, stage.view_begin);
  const int end = stage.view_end < 0 ? num_views : std::min(stage.view_end, num_views);
  const std::vector<std::pair<int, int>> pending =
      PendingPasses(ws, begin, end, options, stage, PassRecords(ws, options, stage.segmentation));
  DepthStageMemory memory;
  memory.passes = static_cast<int>(pending.size());
  const PassBytes largest = LargestPass(ws, options, pending, 0, 0, budget);
  if (largest.view < 0) {
    memory.passes = 0;
    return memory;
  }
  memory.device_bytes = largest.total;
  memory.largest_buffer = largest.largest;
  memory.view = ws.model.views[largest.view].name;
  memory.pass = largest.pass;
  memory.pass_name = PassName(largest.pass, options);
  memory.breakdown = largest.buffers.Describe();
  // Host: every image the shard reads (gray float + RGB), the previous pass's 5-channel maps
  // of those views, instance labels, plus one pass's packed arrays and output copies.
  std::vector<bool> used(num_views, false);
  for (const auto& [view, pass] : pending) {
    used[view] = true;
    for (int s : ws.problems[view].srcs) used[s] = true;
  }
  for (int v = 0; v < num_views; ++v) {
    if (!used[v]) continue;
    const uint64_t n = static_cast<uint64_t>(ws.model.views[v].camera.width) * ws.model.views[v].camera.height;
    memory.host_bytes += n * (4 + 3);
    if (options.num_geom_passes > 0) memory.host_bytes += n * 5 * sizeof(float);
    if (options.UsesInstanceMasks()) memory.host_bytes += n * sizeof(uint16_t);
  }
  const PatchMatchBuffers& b = largest.buffers;
  memory.host_bytes += b.images + b.depths + b.init_depth + b.init_normal +
                       3 * (b.out_depth + b.out_normal + b.out_cost);
  return memory;
}

void CheckDepthStageMemory(const DepthStageMemory& memory, const Workspace& ws,
                           const PatchMatchOptions& requested, const DepthStageOptions& stage,
                           const DeviceInfo& device) {
  if (memory.passes == 0) return;
  const PatchMatchOptions options =
      ResolvePhotometricScale(ws.model, ResolveDeformedOffset(ws, requested, stage.segmentation));
  const DeviceMemoryBudget budget = stage.DeviceBudget(device);
  const uint64_t limit = budget.total;
  const uint64_t max_allocation = budget.largest_buffer;
  if (memory.device_bytes <= limit && memory.largest_buffer <= max_allocation) return;

  const int num_views = static_cast<int>(ws.model.views.size());
  const int begin = std::max(0, stage.view_begin);
  const int end = stage.view_end < 0 ? num_views : std::min(stage.view_end, num_views);
  const std::vector<std::pair<int, int>> pending =
      PendingPasses(ws, begin, end, options, stage, PassRecords(ws, options, stage.segmentation));
  const auto fits = [&](int side_cap, int src_cap) {
    const PassBytes p = LargestPass(ws, options, pending, side_cap, src_cap, budget);
    return p.total <= limit && p.largest <= max_allocation;
  };
  // The largest --max_image_size that fits (memory grows with the image size).
  int longest = 0, most_sources = 0;
  for (const auto& [view, pass] : pending) {
    longest = std::max({longest, ws.model.views[view].camera.width, ws.model.views[view].camera.height});
    for (int s : ws.problems[view].srcs) {
      longest = std::max({longest, ws.model.views[s].camera.width, ws.model.views[s].camera.height});
    }
    most_sources = std::max(most_sources, static_cast<int>(ws.problems[view].srcs.size()));
  }
  std::string size_advice;
  constexpr int kSmallestSide = 16;
  if (longest > kSmallestSide && fits(kSmallestSide, 0)) {
    int lo = kSmallestSide, hi = longest - 1;  // fits(lo) holds
    while (lo < hi) {
      const int mid = lo + (hi - lo + 1) / 2;
      if (fits(mid, 0)) lo = mid;
      else hi = mid - 1;
    }
    size_advice = "--max_image_size " + std::to_string(lo) + " fits";
  } else {
    size_advice = "no --max_image_size alone fits";
  }
  std::string source_advice;
  int sources = most_sources - 1;
  while (sources >= 1 && !fits(0, sources)) --sources;
  source_advice = sources >= 1 ? "--max_src_images " + std::to_string(sources) + " fits"
                               : "no --max_src_images alone fits";

  const std::string where = "view '" + memory.view + "' (" + memory.pass_name + ")";
  std::string problem;
  if (memory.device_bytes > limit) {
    problem = where + " needs " + FormatBytes(memory.device_bytes) + " of device memory (" +
              memory.breakdown + ") but " +
              (stage.max_device_memory == "auto"
                   ? device.name + " has " + FormatBytes(limit) + " (its global memory)"
                   : "--max_device_memory " + stage.max_device_memory + " allows " + FormatBytes(limit));
  } else {
    problem = "a buffer of " + FormatBytes(memory.largest_buffer) + " is needed but " + device.name +
              " allows at most " + FormatBytes(max_allocation) +
              " in one allocation (CL_DEVICE_MAX_MEM_ALLOC_SIZE)";
  }
  throw Error(problem + "; lower --max_image_size (" + size_advice + ") or --max_src_images (" +
              source_advice + "), or raise --max_device_memory");
}

void CheckDepthStageHostMemory(const DepthStageMemory& memory, const Workspace& ws,
                               const DeviceInfo& device) {
  if (memory.passes == 0) return;
  const uint64_t available = AvailableHostBytes();
  // A CPU device (PoCL, the reference) allocates its buffers in host memory.
  const bool device_on_host = device.type == "cpu";
  const uint64_t needed = memory.host_bytes + (device_on_host ? memory.device_bytes : 0);
  if (available == 0 || needed <= available) return;
  int longest = 0;
  for (const View& view : ws.model.views) {
    longest = std::max({longest, view.camera.width, view.camera.height});
  }
  // Both parts grow with the pixel count, so with the square of the image side.
  const int fits = static_cast<int>(longest * std::sqrt(0.9 * static_cast<double>(available) / needed));
  std::string parts = FormatBytes(memory.host_bytes) + " for images and maps";
  if (device_on_host) {
    parts += ", " + FormatBytes(memory.device_bytes) + " for the buffers of view pass '" + memory.view +
             "' on " + device.name + ", a CPU device that uses host memory";
  }
  throw Error("the depth stage needs " + FormatBytes(needed) + " of host memory (" + parts +
              ") but " + FormatBytes(available) + " are available; lower --max_image_size (" +
              (fits >= 16 ? "about " + std::to_string(fits) + " fits" : std::string("to below 16")) +
              ") or --max_src_images");
}

DepthStageReport RunDepthStage(const Workspace& ws, const PatchMatchOptions& options,
                               const DepthStageOptions& stage) {
  const std::unique_ptr<Cluster> single = MakeSingleProcessCluster();
  return RunDepthStage(ws, options, stage, *single);
}

PatchMatchOptions ResolvePhotometricScale(const Model& model, PatchMatchOptions options) {
  if (options.photometric_scale != "auto") return options;
  int64_t largest = 0;
  for (const View& view : model.views) {
    largest = std::max(largest, static_cast<int64_t>(view.camera.width) * view.camera.height);
  }
  options.photometric_scale =
      largest >= kCoarseToFineMinPixels && options.num_geom_passes >= 2 ? "2" : "1";
  return options;
}

PatchMatchOptions ResolveDeformedOffset(const Workspace& ws, PatchMatchOptions options,
                                        const SegmentationOptions& segmentation) {
  if (options.deformed_offset != "auto") return options;
  const bool mask_files =
      options.UsesInstanceMasks() &&
      ResolveSegmentationMethod(ws.root, ws.model.views, segmentation) == "sam";
  options.deformed_offset = mask_files ? "paper" : "minimal";
  return options;
}

DepthStageReport RunDepthStage(const Workspace& ws, const PatchMatchOptions& requested,
                               const DepthStageOptions& stage, Cluster& cluster) {
  requested.Check();
  const auto start = std::chrono::steady_clock::now();
  const int num_views = static_cast<int>(ws.model.views.size());
  const int begin = std::max(0, stage.view_begin);
  const int end = stage.view_end < 0 ? num_views : std::min(stage.view_end, num_views);
  Require(begin < end, "--views " + std::to_string(stage.view_begin) + ":" +
                           std::to_string(stage.view_end) + " selects no view (the workspace has " +
                           std::to_string(num_views) + ")");
  const int last_pass = requested.num_geom_passes;
  const bool root = cluster.IsRoot();

  stage.Check();
  const PatchMatchOptions options =
      ResolvePhotometricScale(ws.model, ResolveDeformedOffset(ws, requested, stage.segmentation));
  DepthStageReport report;
  report.photometric_scale = options.PhotometricScale();
  if (options.cost_patch == "deformed") report.deformed_offset = options.deformed_offset;
  report.ranks = cluster.size();
  const PassRecords records(ws, options, stage.segmentation);
  std::unique_ptr<ViewPassRunner> runner;
  RunOnEveryRank(cluster, [&] {
    // --device reference runs the scalar C++ twin of the kernels instead of an OpenCL device.
    const std::string spec = DeviceSpecForRank(stage.device, cluster.local_rank());
    const DeviceInfo device = SelectDepthDevice(spec);
    report.device = IsReferenceDevice(spec) ? reference::DescribeReferenceDevice() : device.Describe();
    // Before any work: the memory it needs fits, the output folder takes files, the masks fit.
    report.memory = EstimateDepthStageMemory(ws, options, stage, stage.DeviceBudget(device));
    CheckDepthStageMemory(report.memory, ws, options, stage, device);
    CheckDepthStageHostMemory(report.memory, ws, device);
    if (report.memory.passes > 0) CheckFolderWritable((fs::path(ws.output_root) / "stereo").string());
    if (options.UsesInstanceMasks()) {
      SegmentationOptions segmentation = stage.segmentation;
      segmentation.Check();
      if (ResolveSegmentationMethod(ws.root, ws.model.views, segmentation) == "sam") {
        for (int view = begin; view < end; ++view) CheckInstanceMask(ws.root, ws.model.views[view], true);
      }
    }
    runner = std::make_unique<ViewPassRunner>(ws, options, stage, spec, device, records);
  });
  const std::vector<std::string> devices = cluster.Gather(cluster.host() + ": " + report.device);
  if (root) report.rank_devices = devices;
  Progress progress((end - begin) * (last_pass + 1), "depth", stage.quiet || !root);
  std::vector<ViewPassResult> results;  // rank 0: every computed view pass, completion order

  for (int pass = 0; pass <= last_pass; ++pass) {
    runner->StartPass(pass);
    // Rank 0 plans: the view passes whose outputs are all valid are skipped.
    std::vector<ClusterTask> tasks;
    if (root) {
      std::vector<std::string> stale;  // "<view>: <what differs>" of outputs another run made
      for (int view = begin; view < end; ++view) {
        const std::string label = ws.model.views[view].name + " (" + PassLabel(pass, options) + ")";
        std::string why;
        if (!stage.overwrite && PassDone(ws, view, pass, options, records.Get(view, pass), &why)) {
          report.skipped.push_back({ws.model.views[view].name, pass, 0, 0.0, 0.0});
          progress.Done(label, 0.0, "skipped: outputs exist and match");
          continue;
        }
        if (!why.empty() && !stage.overwrite) {
          stale.push_back(ws.model.views[view].name + ": " + why);
          report.stale.push_back({ws.model.views[view].name, pass, why});
        }
        tasks.push_back({view, label});
      }
      if (!stale.empty() && !stage.quiet) {
        std::cout << "resume: " << stale.size() << " view pass" << (stale.size() == 1 ? "" : "es")
                  << " (" << PassName(pass, options) << ") "
                  << (stale.size() == 1 ? "was" : "were")
                  << " made from other inputs or options and will be computed again (" << stale[0]
                  << (stale.size() > 1 ? ", ..." : "") << ")\n"
                  << std::flush;
      }
    }
    cluster.RunTasks(
        tasks, [&](int view) { return runner->Run(view, pass).Encode(); },
        [&](int, int rank, const std::string& record) {
          const ViewPassResult r = ViewPassResult::Decode(record, rank);
          const std::string& name = ws.model.views[r.view].name;
          if (!r.em_log.empty() && !stage.quiet) {
            std::printf("  EM %s pass %d: %s\n", name.c_str(), r.pass, r.em_log.c_str());
          }
          const std::string where = cluster.size() > 1 ? "rank " + std::to_string(rank) : "";
          progress.Done(name + " (" + PassLabel(r.pass, options) + ")", r.seconds, where);
          results.push_back(r);
        });
  }
  progress.Finish();

  // The report in (pass, view) order, whichever rank finished first.
  std::sort(results.begin(), results.end(), [](const ViewPassResult& a, const ViewPassResult& b) {
    return std::make_pair(a.pass, a.view) < std::make_pair(b.pass, b.view);
  });
  for (const ViewPassResult& r : results) {
    const std::string& name = ws.model.views[r.view].name;
    ++report.views_computed;
    report.view_seconds.push_back(r.seconds);
    report.evaluations += r.evaluations;
    report.samples += r.samples;
    report.peak_device_bytes = std::max(report.peak_device_bytes, r.peak_device_bytes);
    PassWeights record;
    record.view = name;
    record.pass = r.pass;
    record.w_ms = r.weights[0];
    record.w_rp = r.weights[1];
    record.w_pc = r.weights[2];
    record.em_log = r.em_log;
    report.weights.push_back(record);
    report.computed.push_back({name, r.pass, r.rank, r.seconds, r.evaluations});
    for (const auto& [kernel, k] : r.kernels) {
      report.kernels[kernel].launches += k.launches;
      report.kernels[kernel].seconds += k.seconds;
    }
  }
  report.views_skipped = static_cast<int>(report.skipped.size());
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace sdmvs
