// The depth stage: pass by pass (photometric, then geometric passes), view by view, with
// resume. Pass p of a view reads only pass p-1 outputs of its sources, so the result does not
// depend on the order views are processed in (nor on sharding with --views).
#include "sdmvs/mvs/depth_stage.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sdmvs/core/error.h"
#include "sdmvs/core/image.h"
#include "sdmvs/io/dense_map_io.h"
#include "mvs/pass_inputs.h"
#include "mvs/reference/patch_match_reference.h"
#include "sdmvs/mvs/patch_match.h"
#include "sdmvs/util/atomic_file.h"
#include "sdmvs/util/progress.h"

namespace fs = std::filesystem;

namespace sdmvs {

namespace {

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
  const std::string path =
      (fs::path(ws.output_root) / "stereo" / "previews" / (ws.model.views[view].name + ".depth.png")).string();
  WriteFileAtomically(path, [&](std::ostream& os) {
    os.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
}

bool PassDone(const Workspace& ws, int view, int pass, int last_pass) {
  if (!IsValidDenseMap(IntermediateMapPath(ws, view, pass))) return false;
  if (pass == 0 && !IsValidDenseMap(ws.DepthMapPath(view, "photometric"))) return false;
  if (pass == last_pass && pass > 0 && !IsValidDenseMap(ws.DepthMapPath(view, "geometric"))) return false;
  return true;
}

}  // namespace

bool IsReferenceDevice(const std::string& spec) { return spec == reference::kReferenceDeviceName; }

std::string DescribeDepthDevice(const std::string& spec) {
  return IsReferenceDevice(spec) ? reference::DescribeReferenceDevice() : SelectDevice(spec).Describe();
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

  DepthStageReport report;
  // --device reference runs the scalar C++ twin of the kernels instead of an OpenCL device.
  const bool use_reference = IsReferenceDevice(stage.device);
  DeviceInfo device;
  if (!use_reference) device = SelectDevice(stage.device);
  report.device = use_reference ? reference::DescribeReferenceDevice() : device.Describe();
  // Created on first use: resume needs no device.
  std::unique_ptr<PatchMatch> patch_match;
  std::unique_ptr<reference::PatchMatchReference> patch_match_reference;
  PassInputs inputs(ws, options, stage.segmentation);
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
      if (use_reference && !patch_match_reference) {
        patch_match_reference = std::make_unique<reference::PatchMatchReference>(options);
      } else if (!use_reference && !patch_match) {
        patch_match = std::make_unique<PatchMatch>(device, options);
      }
      const Problem& problem = ws.problems[view];
      const PatchMatchInput in = inputs.Input(view, pass, &previous);
      const PatchMatchOutput out = use_reference ? patch_match_reference->Run(in) : patch_match->Run(in);
      WriteDenseMap(IntermediateMapPath(ws, view, pass), PackPassMaps(out));
      if (pass == 0) WriteUserMaps(ws, view, "photometric", out, problem, options.max_output_cost);
      if (pass == last_pass) {
        if (pass > 0) WriteUserMaps(ws, view, "geometric", out, problem, options.max_output_cost);
        if (stage.write_previews) WriteDepthPreview(ws, view, out, problem, options.max_output_cost);
      }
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
      progress.Done(v.name + " (" + pass_name + ")", out.seconds);
    }
  }
  progress.Finish();
  if (patch_match) report.peak_device_bytes = patch_match->peak_device_bytes();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace sdmvs
