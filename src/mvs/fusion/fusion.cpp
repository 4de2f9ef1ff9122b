// Depth-map fusion (DESIGN §4): ACMMP's consistency rule over all views in order, with
// consumed-pixel marks so that each surface sample becomes one point.
#include "sdmvs/mvs/fusion/fusion.h"

#include <Eigen/Dense>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <iostream>
#include <list>
#include <mutex>
#include <sstream>
#include <thread>

#include "sdmvs/core/error.h"
#include "sdmvs/core/image.h"
#include "mvs/fusion/fusion_rule.h"
#include "sdmvs/dist/cluster.h"
#include "sdmvs/io/dense_map_io.h"
#include "sdmvs/util/atomic_file.h"
#include "sdmvs/util/byte_size.h"
#include "sdmvs/util/digest.h"
#include "sdmvs/util/process_memory.h"
#include "sdmvs/mvs/fusion/fusion_candidates.h"
#include "sdmvs/mvs/fusion/sky_mask.h"

namespace sdmvs {
namespace {

std::string FormatDouble(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// An empty depth map marks a view without maps: it has no pixels and is nobody's source.
void CheckView(const FusionView& view, size_t index) {
  if (view.depth.Empty()) return;
  const std::string what = "fusion view " + std::to_string(index);
  Require(view.depth.channels == 1 && view.depth.width > 0 && view.depth.height > 0,
          what + ": depth map must have 1 channel and a positive size");
  Require(view.normal.width == view.depth.width && view.normal.height == view.depth.height &&
              view.normal.channels == 3,
          what + ": normal map must have 3 channels and the depth map's size (" +
              std::to_string(view.depth.width) + "x" + std::to_string(view.depth.height) + ")");
  Require(view.depth.data.size() == static_cast<size_t>(view.depth.width) * view.depth.height,
          what + ": depth map data size does not match its header");
  Require(view.normal.data.size() ==
              static_cast<size_t>(view.normal.width) * view.normal.height * 3,
          what + ": normal map data size does not match its header");
  Require(view.rgb.empty() ||
              view.rgb.size() == static_cast<size_t>(view.depth.width) * view.depth.height * 3,
          what + ": colour image size does not match the depth map");
}

}  // namespace

void FusionOptions::Check() const {
  Require(min_consistent >= 1 && min_consistent <= 64,
          "--Fusion.min_consistent " + std::to_string(min_consistent) + ": must be in 1..64");
  Require(std::isfinite(max_reproj_error) && max_reproj_error > 0,
          "--Fusion.max_reproj_error " + FormatDouble(max_reproj_error) +
              ": must be a positive number of pixels");
  Require(std::isfinite(max_depth_diff) && max_depth_diff > 0 && max_depth_diff < 1,
          "--Fusion.max_depth_diff " + FormatDouble(max_depth_diff) +
              ": must be a relative difference in (0, 1)");
  Require(std::isfinite(max_normal_error) && max_normal_error > 0 && max_normal_error <= 180,
          "--Fusion.max_normal_error " + FormatDouble(max_normal_error) +
              ": must be an angle in (0, 180] degrees");
  Require(input_type == "geometric" || input_type == "photometric",
          "--Fusion.input_type '" + input_type + "': allowed values are geometric, photometric");
  Require(max_image_size >= 0,
          "--Fusion.max_image_size " + std::to_string(max_image_size) + ": must be >= 0");
  Require(sky == "remove" || sky == "keep",
          "--Fusion.sky '" + sky + "': allowed values are remove, keep");
}

void FusionOptions::Print() const {
  std::cout << "[Fusion]\n";
  VisitFusionOptions(*this, [](const char* name, const auto& value, const char*) {
    std::cout << "  " << name << " = " << value << "\n";
  });
}

void CropToBox(PointCloud* cloud, const Eigen::Vector3f& min, const Eigen::Vector3f& max) {
  std::vector<uint8_t> keep(cloud->points.size());
  for (size_t i = 0; i < keep.size(); ++i) {
    const Eigen::Vector3f& p = cloud->points[i];
    keep[i] = !((p.array() < min.array()).any() || (p.array() > max.array()).any());
  }
  KeepPoints(cloud, keep);
}

PointCloud FuseDepthMaps(const std::vector<FusionView>& views, const std::vector<Problem>& problems,
                         const FusionOptions& options) {
  options.Check();
  Require(problems.size() == views.size(),
          "fusion: " + std::to_string(problems.size()) + " problems for " +
              std::to_string(views.size()) + " views");
  for (size_t i = 0; i < views.size(); ++i) {
    CheckView(views[i], i);
    for (int s : problems[i].srcs) {
      Require(s >= 0 && static_cast<size_t>(s) < views.size(),
              "fusion: view " + std::to_string(i) + " names source " + std::to_string(s) +
                  ", but there are " + std::to_string(views.size()) + " views");
    }
  }

  using namespace fusion_rule;
  std::vector<ProjectionCache> cameras;
  cameras.reserve(views.size());
  for (const FusionView& view : views) {
    cameras.emplace_back(view.camera, view.depth.width, view.depth.height);
  }
  std::vector<std::vector<uint8_t>> consumed(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    consumed[i].assign(static_cast<size_t>(views[i].depth.width) * views[i].depth.height, 0);
  }
  const Thresholds limits(options);

  struct Match {
    size_t pixel;
    Agreement agreement;
  };
  std::vector<Match> matches;
  std::vector<Agreement> agreements;

  PointCloud cloud;
  for (size_t ref = 0; ref < views.size(); ++ref) {
    const FusionView& rv = views[ref];
    if (rv.depth.Empty()) continue;
    const ProjectionCache& rc = cameras[ref];
    const int width = rv.depth.width;
    const int height = rv.depth.height;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const size_t ref_pixel = static_cast<size_t>(y) * width + x;
        if (consumed[ref][ref_pixel]) continue;
        RefPixel rp;
        if (!MakeRefPixel(rv, rc, x, y, &rp)) continue;

        matches.clear();
        for (int s : problems[ref].srcs) {
          if (static_cast<size_t>(s) == ref) continue;
          const FusionView& sv = views[s];
          if (sv.depth.Empty()) continue;
          size_t src_pixel = 0;
          if (!ProjectToSource(cameras[s], rp.X, &src_pixel)) continue;
          if (consumed[s][src_pixel]) continue;
          Match m{src_pixel, {static_cast<uint32_t>(s), {}, {}, nullptr}};
          if (!SourceAgrees(rp, rc, sv, cameras[s], src_pixel, limits, &m.agreement.point,
                            &m.agreement.normal)) {
            continue;
          }
          if (!sv.rgb.empty()) m.agreement.rgb = &sv.rgb[3 * src_pixel];
          matches.push_back(m);
        }
        if (static_cast<int>(matches.size()) < options.min_consistent) continue;

        agreements.clear();
        for (const Match& m : matches) {
          agreements.push_back(m.agreement);
          consumed[m.agreement.view][m.pixel] = 1;
        }
        consumed[ref][ref_pixel] = 1;
        AppendFusedPoint(rp, static_cast<uint32_t>(ref),
                         rv.rgb.empty() ? nullptr : &rv.rgb[3 * ref_pixel], agreements, &cloud);
      }
    }
  }
  return cloud;
}

namespace {

// Per view, the sparse points it observes (world coordinates): where SfM found structure.
using SparseObservations = std::vector<std::vector<Eigen::Vector3d>>;
SparseObservations ObservedPoints(const Model& model) {
  SparseObservations observed(model.views.size());
  for (const SparsePoint& point : model.points) {
    for (int v : point.views) {
      if (v >= 0 && v < static_cast<int>(observed.size())) observed[v].push_back(point.xyz);
    }
  }
  return observed;
}

// Sets the depth of the view's sky pixels (sky_mask.h) to 0, so that they make no point.
void RemoveSky(const std::vector<Eigen::Vector3d>& observed, FusionView* view) {
  if (view->rgb.empty()) return;
  std::vector<Eigen::Vector2d> pixels;
  pixels.reserve(observed.size());
  for (const Eigen::Vector3d& X : observed) {
    double z = 0;
    const Eigen::Vector2d uv = view->camera.Project(X, &z);
    if (z > 0) pixels.push_back(uv);
  }
  const std::vector<uint8_t> sky = SkyMask(view->depth.width, view->depth.height, view->rgb, pixels);
  for (size_t i = 0; i < sky.size(); ++i) {
    if (!sky[i]) continue;
    ++view->sky_pixels;
    view->depth.data[i] = 0;
  }
}

// Loads one view's maps and colours at the maps' resolution. Views without sources may have
// no maps (the depth stage had nothing to match them against); they come back empty.
FusionView LoadFusionView(const Workspace& workspace, int index, const FusionOptions& options,
                          const SparseObservations& observed) {
  FusionView view;
  const View& model_view = workspace.model.views[index];
  const std::string depth_path = workspace.DepthMapPath(index, options.input_type);
  const std::string normal_path = workspace.NormalMapPath(index, options.input_type);
  if (!std::filesystem::exists(depth_path)) {
    if (workspace.problems[index].srcs.empty()) return view;
    std::string hint = "run 'sdmvs depth' first";
    if (options.input_type == "geometric" &&
        std::filesystem::exists(workspace.DepthMapPath(index, "photometric"))) {
      hint = "only photometric maps exist: use --Fusion.input_type photometric";
    }
    throw Error("fusion: missing depth map " + depth_path + " (" + hint + ")");
  }
  Require(std::filesystem::exists(normal_path),
          "fusion: missing normal map " + normal_path + " (run 'sdmvs depth' first)");
  view.depth = ReadDenseMap(depth_path);
  view.normal = ReadDenseMap(normal_path);
  Require(view.depth.channels == 1, "fusion: " + depth_path + " has " +
                                        std::to_string(view.depth.channels) +
                                        " channels, expected 1");
  Require(view.normal.channels == 3 && view.normal.width == view.depth.width &&
              view.normal.height == view.depth.height,
          "fusion: " + normal_path + " is " + std::to_string(view.normal.width) + "x" +
              std::to_string(view.normal.height) + "x" + std::to_string(view.normal.channels) +
              ", expected " + std::to_string(view.depth.width) + "x" +
              std::to_string(view.depth.height) + "x3 like " + depth_path);
  view.camera = model_view.camera.Resized(view.depth.width, view.depth.height);
  Image image = LoadImage(model_view.path);
  if (image.width != view.depth.width || image.height != view.depth.height) {
    image = ResizeImage(image, view.depth.width, view.depth.height);
  }
  view.rgb = std::move(image.rgb);
  if (options.sky == "remove") RemoveSky(observed[index], &view);
  return view;
}

// The digest of the maps fusion reads for `view`: the record of the depth pass that wrote them,
// else (maps another tool wrote) their bytes; "none" for a view without maps.
std::string MapsDigest(const Workspace& workspace, int view, const std::string& kind) {
  DigestRecord record;
  if (ReadDigestRecord(workspace.MapsRecordName(view, kind), &record)) return record.Digest();
  const std::string depth = workspace.DepthMapPath(view, kind);
  const std::string normal = workspace.NormalMapPath(view, kind);
  if (!std::filesystem::exists(depth) || !std::filesystem::exists(normal)) return "none";
  return FileBytesDigest(depth) + " " + FileBytesDigest(normal);
}

// Resume: true (and the point count in *report) when fused.ply and its .vis are there and its
// digest record equals `expected`.
bool FusedCloudExists(const DigestRecord& expected, FusionReport* report) {
  if (!std::filesystem::exists(report->path)) return false;
  std::string why;
  if (!DigestMatches(report->path, expected, &why)) {
    report->stale = why;
    std::cout << "fusion: " << report->path << " was made from other inputs or options (" << why
              << "), fusing again\n";
    return false;
  }
  try {
    report->num_points = ReadPly(report->path).points.size();
    const std::string vis = report->path + ".vis";
    if (report->num_points == 0 ||
        (std::filesystem::exists(vis) && ReadPlyVisibility(vis).size() == report->num_points)) {
      std::cout << "fusion: " << report->path
                << " exists, skipped (its digest record matches this run's inputs and options)\n";
      report->reused = true;
      return true;
    }
    std::cout << "fusion: " << vis << " is missing or does not match, fusing again\n";
  } catch (const Error& e) {
    std::cout << "fusion: " << report->path << " is unreadable, fusing again (" << e.what()
              << ")\n";
  }
  return false;
}

// fused.ply and fused.ply.vis together, then the digest record; a stale .vis would not match an
// empty cloud, and a stale record would vouch for a half-rewritten cloud.
void WriteFusedCloud(const Workspace& workspace, const DigestRecord& record, PointCloud* cloud,
                     FusionReport* report) {
  RemoveDigestRecord(report->path);
  if (workspace.has_roi) {
    CropToBox(cloud, workspace.roi_min.cast<float>(), workspace.roi_max.cast<float>());
    SupportPlaneOptions support;
    support.mode = workspace.support_plane;
    report->support_plane = RemoveSupportPlane(cloud, workspace.model, workspace.roi_min, workspace.roi_max, support);
    report->support_plane_tested = true;
  }
  // fused.ply.vis names images by their index in the model file (COLMAP's image order, which
  // delaunay_mesher reads them in), not by sdmvs's view order (sorted by image id).
  for (std::vector<uint32_t>& views : cloud->visibility) {
    for (uint32_t& view : views) {
      const int order = workspace.model.views[view].file_order;
      if (order >= 0) view = static_cast<uint32_t>(order);
    }
  }
  WritePlyVisibility(report->path, *cloud);
  if (cloud->points.empty()) std::filesystem::remove(report->path + ".vis");
  WriteDigestRecord(report->path, record);
  report->num_points = cloud->points.size();
  report->digest = record.Digest();
}

void CheckProblems(const Workspace& workspace) {
  Require(workspace.problems.size() == workspace.model.views.size(),
          "fusion: the workspace has " + std::to_string(workspace.problems.size()) +
              " problems for " + std::to_string(workspace.model.views.size()) + " views");
}

std::string CandidatesPath(const Workspace& workspace, int view) {
  return (std::filesystem::path(workspace.output_root) / "stereo" / "fusion" /
          (workspace.model.views[view].name + ".candidates.bin"))
      .string();
}

// A rank's most recently used fusion views (a reference and its sources), so that neighbouring
// reference views share their loads without every map of the job in memory.
class FusionViewCache {
 public:
  FusionViewCache(const Workspace& workspace, const FusionOptions& options, size_t capacity)
      : workspace_(workspace),
        options_(options),
        capacity_(std::max<size_t>(1, capacity)),
        observed_(ObservedPoints(workspace.model)) {}

  const FusionView* Get(int view) {
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (it->first == view) {
        entries_.splice(entries_.begin(), entries_, it);  // most recent first
        return &entries_.front().second;
      }
    }
    entries_.emplace_front(view, LoadFusionView(workspace_, view, options_, observed_));
    // Keep what this task still needs: eviction happens only beyond the capacity.
    while (entries_.size() > capacity_) entries_.pop_back();
    return &entries_.front().second;
  }

 private:
  const Workspace& workspace_;
  const FusionOptions& options_;
  size_t capacity_;
  SparseObservations observed_;
  std::list<std::pair<int, FusionView>> entries_;
};

}  // namespace

namespace {

// The host bytes fusion needs whatever it finds: every view's depth (1 float), normal (3
// floats), RGB (3 bytes) and consumed mark (1 byte), and per loader thread one image being
// decoded (gray float, RGB and OpenCV's float copy).
uint64_t FusionMapBytes(const Workspace& workspace) {
  uint64_t maps = 0, decode = 0;
  for (const View& view : workspace.model.views) {
    const uint64_t n = static_cast<uint64_t>(view.camera.width) * view.camera.height;
    maps += n * (4 + 12 + 3 + 1);
    decode = std::max(decode, n * (4 + 3 + 16));
  }
  return maps + 4 * decode;
}

}  // namespace

void CheckFusionHostMemory(const Workspace& workspace) {
  const uint64_t available = AvailableHostBytes();
  const uint64_t needed = FusionMapBytes(workspace);
  if (available == 0 || needed <= available) return;
  int longest = 0;
  for (const View& view : workspace.model.views) {
    longest = std::max({longest, view.camera.width, view.camera.height});
  }
  const int fits = static_cast<int>(longest * std::sqrt(0.9 * static_cast<double>(available) / needed));
  throw Error("fusion needs " + FormatBytes(needed) + " of host memory for the maps and images of " +
              std::to_string(workspace.model.views.size()) + " views (it holds all of them) but " +
              FormatBytes(available) + " are available; lower --max_image_size (about " +
              std::to_string(fits) + " fits)");
}

uint64_t EstimateFusionHostBytes(const Workspace& workspace, const FusionOptions& options) {
  uint64_t pixels = 0;
  for (const View& view : workspace.model.views) {
    pixels += static_cast<uint64_t>(view.camera.width) * view.camera.height;
  }
  // Each point consumes its reference pixel and >= min_consistent source pixels, so there are
  // at most pixels / (min_consistent + 1) points. Per point: position, normal, colour and the
  // visibility list (vector + heap block) with growth slack 2x, then the PLY and .vis bytes.
  const uint64_t max_points = pixels / (options.min_consistent + 1);
  const uint64_t per_point = 2 * (12 + 12 + 3 + 24) + 32 + 27 + 8 + 4 * (options.min_consistent + 1);
  return FusionMapBytes(workspace) + max_points * per_point;
}

DigestRecord FusionRecord(const Workspace& workspace, const FusionOptions& options) {
  DigestRecord record = DigestRecord::ForOutput("fused.ply");
  // max_image_size is informational: the maps carry their own size.
  record.AddOptions("Fusion", options, [](const auto& o, auto&& visit) { VisitFusionOptions(o, visit); },
                    {"max_image_size"});
  std::string roi = "none";
  if (workspace.has_roi) {
    roi = workspace.roi_source;
    for (int k = 0; k < 3; ++k) roi += " " + DigestValue(workspace.roi_min[k]);
    for (int k = 0; k < 3; ++k) roi += " " + DigestValue(workspace.roi_max[k]);
  }
  record.Add("roi", roi);
  record.Add("support_plane", workspace.support_plane);
  for (size_t v = 0; v < workspace.model.views.size(); ++v) {
    const int view = static_cast<int>(v);
    record.Add("view " + std::to_string(v), workspace.DescribeViewForDigest(view) + " maps " +
                                                MapsDigest(workspace, view, options.input_type));
  }
  return record;
}

FusionReport RunFusion(const Workspace& workspace, const FusionOptions& options, bool overwrite) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  FusionReport report;
  report.path = workspace.FusedPath();
  CheckProblems(workspace);
  const DigestRecord record = FusionRecord(workspace, options);
  report.digest = record.Digest();
  if (!overwrite && FusedCloudExists(record, &report)) return report;
  CheckFusionHostMemory(workspace);

  // Before reading every map: the output folder must take the cloud.
  CheckFolderWritable(workspace.output_root);
  const int num_views = static_cast<int>(workspace.model.views.size());
  std::vector<FusionView> views(num_views);
  const SparseObservations observed = ObservedPoints(workspace.model);

  // Reading and decoding is independent per view; a few threads hide the disk and decoder.
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int num_threads = std::max(1, std::min({num_views, 4, cores}));
  std::atomic<int> next{0};
  std::mutex error_mutex;
  std::exception_ptr first_error;
  int first_error_view = num_views;
  // Views are handed out in order, so every view below a failing one has been taken when it
  // fails; keeping the lowest failing view's error makes the message the same in every run
  // (not whichever thread failed first).
  auto worker = [&]() {
    for (int i = next++; i < num_views; i = next++) {
      try {
        views[i] = LoadFusionView(workspace, i, options, observed);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (i < first_error_view) {
          first_error = std::current_exception();
          first_error_view = i;
        }
        next = num_views;
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < num_threads; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& thread : threads) thread.join();
  if (first_error) std::rethrow_exception(first_error);

  for (const FusionView& view : views) {
    report.sky_pixels += view.sky_pixels;
    report.sky_views += view.sky_pixels > 0;
  }
  PointCloud cloud = FuseDepthMaps(views, workspace.problems, options);
  WriteFusedCloud(workspace, record, &cloud, &report);
  report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

FusionReport RunFusion(const Workspace& workspace, const FusionOptions& options, bool overwrite,
                       Cluster& cluster) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  FusionReport report;
  report.path = workspace.FusedPath();
  bool skip = false;
  DigestRecord record;
  RunOnRoot(cluster, [&] {
    CheckProblems(workspace);
    record = FusionRecord(workspace, options);
    report.digest = record.Digest();
    skip = !overwrite && FusedCloudExists(record, &report);
    if (!skip) CheckFolderWritable(workspace.output_root);
  });
  if (cluster.Broadcast(skip ? "skip" : "") == "skip") return report;

  // Phase 1, one task per reference view on any rank: its candidates go to the shared
  // workspace, its map size to rank 0.
  const int num_views = static_cast<int>(workspace.model.views.size());
  size_t max_sources = 0;
  for (const Problem& problem : workspace.problems) {
    max_sources = std::max(max_sources, problem.srcs.size());
  }
  FusionViewCache cache(workspace, options, 2 * (max_sources + 1));
  std::vector<FusionMapFrame> frames(num_views);
  std::vector<ClusterTask> tasks;
  if (cluster.IsRoot()) {
    for (int view = 0; view < num_views; ++view) {
      tasks.push_back({view, "fusion of " + workspace.model.views[view].name});
    }
  }
  cluster.RunTasks(
      tasks,
      [&](int ref) {
        // The cache holds 2 * (1 + max sources) views, so none of this task's is evicted.
        std::vector<const FusionView*> views(num_views, nullptr);
        views[ref] = cache.Get(ref);
        for (int s : workspace.problems[ref].srcs) {
          if (s >= 0 && s < num_views && s != ref) views[s] = cache.Get(s);
        }
        const FusionCandidates candidates =
            FindFusionCandidates(views, workspace.problems, options, ref);
        WriteFusionCandidates(CandidatesPath(workspace, ref), candidates);
        return std::to_string(candidates.width) + " " + std::to_string(candidates.height);
      },
      [&](int ref, int, const std::string& record) {
        FusionMapFrame& frame = frames[ref];
        std::istringstream(record) >> frame.width >> frame.height;
        if (frame.width > 0) {
          frame.camera = workspace.model.views[ref].camera.Resized(frame.width, frame.height);
        }
      });

  // Phase 2 on rank 0, in view order: the consumed marks make it sequential, and cheap.
  RunOnRoot(cluster, [&] {
    FusionMerger merger(frames, options);
    for (int ref = 0; ref < num_views; ++ref) {
      const std::string path = CandidatesPath(workspace, ref);
      merger.Add(ReadFusionCandidates(path));
    }
    PointCloud cloud = merger.Take();
    WriteFusedCloud(workspace, record, &cloud, &report);
    std::error_code ignored;
    for (int ref = 0; ref < num_views; ++ref) {
      std::filesystem::remove(CandidatesPath(workspace, ref), ignored);
    }
    std::filesystem::remove(std::filesystem::path(CandidatesPath(workspace, 0)).parent_path(),
                            ignored);  // only when empty
  });
  report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace sdmvs
