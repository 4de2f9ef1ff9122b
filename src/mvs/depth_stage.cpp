// The depth stage: pass by pass (photometric, then geometric passes), view by view, with
// resume. Pass p of a view reads only pass p-1 outputs of its sources, so the result does not
// depend on the order views are processed in (nor on sharding with --views).
#include "sdmvs/mvs/depth_stage.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/core/image.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/mvs/patch_match.h"
#include "sdmvs/mvs/reliable_pixels.h"
#include "sdmvs/util/atomic_file.h"
#include "sdmvs/util/byte_size.h"
#include "sdmvs/util/progress.h"

namespace fs = std::filesystem;

namespace sdmvs {

namespace {

std::string IntermediatePath(const Workspace& ws, int view, int pass) {
  return (fs::path(ws.output_root) / "stereo" / "intermediate" /
          (ws.model.views[view].name + ".pass" + std::to_string(pass) + ".bin"))
      .string();
}

// Images at the working resolution, loaded once per view.
class ImageCache {
 public:
  explicit ImageCache(const Workspace& ws) : ws_(ws) {}
  const Image& Get(int view) {
    auto it = images_.find(view);
    if (it != images_.end()) return it->second;
    const View& v = ws_.model.views[view];
    Image image = LoadImage(v.path);
    if (image.width != v.camera.width || image.height != v.camera.height) {
      image = ResizeImage(image, v.camera.width, v.camera.height);
    }
    return images_.emplace(view, std::move(image)).first->second;
  }

 private:
  const Workspace& ws_;
  std::map<int, Image> images_;
};

// The previous pass's 5-channel maps (depth, normal, cost), read once per pass.
class PassMapCache {
 public:
  PassMapCache(const Workspace& ws, int pass) : ws_(ws), pass_(pass) {}
  const DenseMap& Get(int view) {
    auto it = maps_.find(view);
    if (it != maps_.end()) return it->second;
    const std::string path = IntermediatePath(ws_, view, pass_);
    if (!fs::exists(path)) {
      throw Error("view '" + ws_.model.views[view].name + "' has no pass-" +
                  std::to_string(pass_) + " maps (" + path +
                  "); when sharding with --views, run every shard's earlier passes first");
    }
    DenseMap map = ReadDenseMap(path);
    const Camera& c = ws_.model.views[view].camera;
    Require(map.width == c.width && map.height == c.height && map.channels == 5,
            "'" + path + "' does not match view '" + ws_.model.views[view].name +
                "' (stale output from another --max_image_size? use --overwrite)");
    return maps_.emplace(view, std::move(map)).first->second;
  }

 private:
  const Workspace& ws_;
  int pass_;
  std::map<int, DenseMap> maps_;
};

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

// COLMAP-facing maps: depth 0 (and normal 0) where the cost is too high or out of range.
void WriteUserMaps(const Workspace& ws, int view, const std::string& kind,
                   const PatchMatchOutput& out, const Problem& problem, float max_cost) {
  DenseMap depth = out.depth, normal = out.normal;
  const size_t N = depth.data.size();
  for (size_t i = 0; i < N; ++i) {
    const float d = depth.data[i];
    const bool valid = out.cost.data[i] <= max_cost && d >= problem.depth_min &&
                       d <= problem.depth_max && std::isfinite(d);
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
                       const Problem& problem, float max_cost) {
  const int W = out.depth.width, H = out.depth.height;
  cv::Mat gray(H, W, CV_8UC1);
  cv::Mat invalid(H, W, CV_8UC1);
  const double range = problem.depth_max - problem.depth_min;
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const float d = out.depth.At(x, y);
      const bool valid = out.cost.At(x, y) <= max_cost && d >= problem.depth_min && d <= problem.depth_max;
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

bool UserMapsValid(const Workspace& ws, int view, const std::string& kind) {
  const Camera& c = ws.model.views[view].camera;
  return IsValidDenseMap(ws.DepthMapPath(view, kind), c.width, c.height, 1) &&
         IsValidDenseMap(ws.NormalMapPath(view, kind), c.width, c.height, 3) &&
         IsValidDenseMap(ws.CostMapPath(view, kind), c.width, c.height, 1);
}

// A pass is done when its intermediate file (written last) and the maps it makes exist, are
// complete and have the view's size. (The preview is written before the intermediate file too,
// but a missing preview alone is no reason to recompute a pass.)
bool PassDone(const Workspace& ws, int view, int pass, int last_pass) {
  const Camera& c = ws.model.views[view].camera;
  if (!IsValidDenseMap(IntermediatePath(ws, view, pass), c.width, c.height, 5)) return false;
  if (pass == 0 && !UserMapsValid(ws, view, "photometric")) return false;
  if (pass == last_pass && pass > 0 && !UserMapsValid(ws, view, "geometric")) return false;
  return true;
}

// The view passes still to do, in the order the stage runs them.
std::vector<std::pair<int, int>> PendingPasses(const Workspace& ws, int begin, int end,
                                               int last_pass, const DepthStageOptions& stage) {
  std::vector<std::pair<int, int>> pending;
  for (int pass = 0; pass <= last_pass; ++pass) {
    for (int view = begin; view < end; ++view) {
      if (stage.overwrite || !PassDone(ws, view, pass, last_pass)) {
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
                      const std::vector<std::pair<int, int>>& pending, int side_cap, int src_cap) {
  PassBytes result;
  for (const auto& [view, pass] : pending) {
    const std::vector<int>& srcs = ws.problems[view].srcs;
    if (srcs.empty()) continue;
    const size_t count = src_cap > 0 ? std::min<size_t>(srcs.size(), src_cap) : srcs.size();
    std::vector<std::array<int, 2>> sources;
    for (size_t k = 0; k < count; ++k) sources.push_back(CappedSize(ws.model.views[srcs[k]].camera, side_cap));
    const std::array<int, 2> ref = CappedSize(ws.model.views[view].camera, side_cap);
    const PatchMatchBuffers buffers =
        PatchMatchBuffers::For(PatchMatchPassShape::For(ref[0], ref[1], sources, pass, options), options);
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

std::string PassName(int pass) {
  return pass == 0 ? "photometric pass" : "geometric pass " + std::to_string(pass);
}

}  // namespace

void DepthStageOptions::Check() const {
  Require(!device.empty(), "--device must not be empty (auto | cpu | gpu | <platform>:<device>)");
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

std::string DepthStageMemory::Describe() const {
  if (passes == 0) return "nothing to compute (every view pass is done)";
  return "device up to " + FormatBytes(device_bytes) + " per view pass (largest: '" + view + "', " +
         PassName(pass) + ": " + breakdown + "), largest buffer " + FormatBytes(largest_buffer) +
         "; host " + FormatBytes(host_bytes) + " for the depth stage";
}

DepthStageMemory EstimateDepthStageMemory(const Workspace& ws, const PatchMatchOptions& options,
                                          const DepthStageOptions& stage) {
  const int num_views = static_cast<int>(ws.model.views.size());
  const int begin = std::max(0, stage.view_begin);
  const int end = stage.view_end < 0 ? num_views : std::min(stage.view_end, num_views);
  const std::vector<std::pair<int, int>> pending =
      PendingPasses(ws, begin, end, options.num_geom_passes, stage);
  DepthStageMemory memory;
  memory.passes = static_cast<int>(pending.size());
  const PassBytes largest = LargestPass(ws, options, pending, 0, 0);
  if (largest.view < 0) {
    memory.passes = 0;
    return memory;
  }
  memory.device_bytes = largest.total;
  memory.largest_buffer = largest.largest;
  memory.view = ws.model.views[largest.view].name;
  memory.pass = largest.pass;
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
  memory.host_bytes += b.images + b.laplacians + b.depths + b.init_depth + b.init_normal +
                       3 * (b.out_depth + b.out_normal + b.out_cost);
  return memory;
}

void CheckDepthStageMemory(const DepthStageMemory& memory, const Workspace& ws,
                           const PatchMatchOptions& options, const DepthStageOptions& stage,
                           const DeviceInfo& device) {
  if (memory.passes == 0) return;
  const uint64_t limit = stage.DeviceMemoryLimit(device);
  const uint64_t max_allocation = device.max_allocation > 0 ? device.max_allocation : limit;
  if (memory.device_bytes <= limit && memory.largest_buffer <= max_allocation) return;

  const int num_views = static_cast<int>(ws.model.views.size());
  const int begin = std::max(0, stage.view_begin);
  const int end = stage.view_end < 0 ? num_views : std::min(stage.view_end, num_views);
  const std::vector<std::pair<int, int>> pending =
      PendingPasses(ws, begin, end, options.num_geom_passes, stage);
  const auto fits = [&](int side_cap, int src_cap) {
    const PassBytes p = LargestPass(ws, options, pending, side_cap, src_cap);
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

  const std::string where = "view '" + memory.view + "' (" + PassName(memory.pass) + ")";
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

DepthStageReport RunDepthStage(const Workspace& ws, const PatchMatchOptions& options,
                               const DepthStageOptions& stage) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const int num_views = static_cast<int>(ws.model.views.size());
  const int begin = std::max(0, stage.view_begin);
  const int end = stage.view_end < 0 ? num_views : std::min(stage.view_end, num_views);
  Require(begin < end, "--views " + std::to_string(stage.view_begin) + ":" +
                           std::to_string(stage.view_end) + " selects no view (the workspace has " +
                           std::to_string(num_views) + ")");
  const int last_pass = options.num_geom_passes;

  stage.Check();
  DepthStageReport report;
  const DeviceInfo device = SelectDevice(stage.device);
  report.device = device.Describe();
  // Before any work: the memory it needs fits, the output folder takes files, the masks fit.
  report.memory = EstimateDepthStageMemory(ws, options, stage);
  CheckDepthStageMemory(report.memory, ws, options, stage, device);
  if (report.memory.passes > 0) CheckFolderWritable((fs::path(ws.output_root) / "stereo").string());
  std::unique_ptr<PatchMatch> patch_match;  // created on first use: resume needs no device
  ImageCache images(ws);
  SegmentationOptions segmentation = stage.segmentation;
  if (options.UsesInstanceMasks()) {
    segmentation.Check();
    segmentation.method = ResolveSegmentationMethod(ws.root, ws.model.views, segmentation);
    if (segmentation.method == "sam") {
      for (int view = begin; view < end; ++view) CheckInstanceMask(ws.root, ws.model.views[view], true);
    }
  }
  std::map<int, LabelMap> labels;  // reference views' instance masks, made once
  std::map<int, std::vector<Eigen::Vector2i>> em_pixels;  // reliable pixels per view (EM)
  Progress progress((end - begin) * (last_pass + 1), "depth", stage.quiet);

  for (int pass = 0; pass <= last_pass; ++pass) {
    PassMapCache previous(ws, pass - 1);
    const std::string pass_name = pass == 0 ? "photometric" : "geometric " + std::to_string(pass);
    for (int view = begin; view < end; ++view) {
      const View& v = ws.model.views[view];
      if (!stage.overwrite && PassDone(ws, view, pass, last_pass)) {
        ++report.views_skipped;
        progress.Done(v.name + " (" + pass_name + ")", 0.0, "skipped: outputs exist");
        continue;
      }
      if (!patch_match) patch_match = std::make_unique<PatchMatch>(device, options);
      const Problem& problem = ws.problems[view];
      PatchMatchInput in;
      in.view_id = static_cast<uint32_t>(view);
      in.pass = pass;
      in.geometric = pass > 0;
      in.depth_min = problem.depth_min;
      in.depth_max = problem.depth_max;
      in.ref.camera = v.camera;
      in.ref.gray = images.Get(view).gray.data();
      if (options.UsesInstanceMasks()) {
        auto it = labels.find(view);
        if (it == labels.end()) {
          it = labels.emplace(view, InstanceMaskForView(ws.root, v, images.Get(view), segmentation)).first;
        }
        in.labels = &it->second;
      }
      if (pass > 0) in.init = &previous.Get(view);
      if (options.em == "on" && pass > 0) {
        auto it = em_pixels.find(view);
        if (it == em_pixels.end()) {
          std::vector<const Image*> src_images;
          std::vector<Camera> src_cams;
          for (int s : problem.srcs) {
            src_images.push_back(&images.Get(s));
            src_cams.push_back(ws.model.views[s].camera);
          }
          EmOptions em;
          em.eta = options.em_eta;
          it = em_pixels.emplace(view, ReliablePixels(images.Get(view), v.camera, src_images, src_cams, em)).first;
        }
        in.em_pixels = &it->second;
      }
      for (int s : problem.srcs) {
        PatchMatchView src;
        src.camera = ws.model.views[s].camera;
        src.gray = images.Get(s).gray.data();
        if (pass > 0) src.depth = &previous.Get(s);
        in.sources.push_back(src);
      }
      const PatchMatchOutput out = patch_match->Run(in);
      // The pass's intermediate file is written last: it marks the pass as done, so a run
      // killed between these writes redoes the pass instead of keeping half of its outputs.
      if (pass == 0) WriteUserMaps(ws, view, "photometric", out, problem, options.max_output_cost);
      if (pass == last_pass) {
        if (pass > 0) WriteUserMaps(ws, view, "geometric", out, problem, options.max_output_cost);
        if (stage.write_previews) WriteDepthPreview(ws, view, out, problem, options.max_output_cost);
      }
      WriteDenseMap(IntermediatePath(ws, view, pass), PackPassMaps(out));
      PassWeights record;
      record.view = v.name;
      record.pass = pass;
      record.w_ms = out.weights[0];
      record.w_rp = out.weights[1];
      record.w_pc = out.weights[2];
      record.em_log = out.em_log;
      report.weights.push_back(record);
      if (!out.em_log.empty() && !stage.quiet) std::printf("  EM %s pass %d: %s\n", v.name.c_str(), pass, out.em_log.c_str());
      ++report.views_computed;
      report.view_seconds.push_back(out.seconds);
      report.evaluations += out.evaluations;
      for (const auto& [name, k] : out.kernels) {
        report.kernels[name].launches += k.launches;
        report.kernels[name].seconds += k.seconds;
      }
      progress.Done(v.name + " (" + pass_name + ")", out.seconds);
    }
  }
  progress.Finish();
  if (patch_match) report.peak_device_bytes = patch_match->peak_device_bytes();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace sdmvs
