// Fusion (DESIGN §4, ACMMP's rule): per reference pixel, project into its sources; a source is
// consistent when reprojection error, relative depth difference and normal angle are all
// below their thresholds; points seen consistently by >= min_consistent views are kept as
// the mean of the consistent 3-D points, normals and colours, and the source pixels used are
// marked consumed.
#pragma once
#include <string>
#include <vector>

#include "sdmvs/core/dense_map.h"
#include "sdmvs/core/model.h"
#include "sdmvs/io/ply.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/fusion/support_plane.h"
#include "sdmvs/util/digest.h"

namespace sdmvs {

struct FusionOptions {
  int min_consistent = 2;            // source views that must agree with the reference
  double max_reproj_error = 2.0;     // pixels, forward-backward
  double max_depth_diff = 0.01;      // relative depth difference
  double max_normal_error = 10.0;    // degrees
  std::string input_type = "geometric";  // geometric | photometric: which maps to fuse
  int max_image_size = 0;            // informational; maps carry their own size
  // remove = pixels of each view's sky mask (sky_mask.h) make no point; keep = fuse them too.
  std::string sky = "remove";

  void Check() const;
  void Print() const;
};

// Calls visit(name, field, help) for every field: the --Fusion.<name> flags, the [Fusion] INI
// keys and the run report. Options is FusionOptions or const FusionOptions.
template <typename Options, typename Visitor>
void VisitFusionOptions(Options& o, Visitor&& visit) {
  visit("min_consistent", o.min_consistent, "source views that must agree with the reference");
  visit("max_reproj_error", o.max_reproj_error, "pixels, forward-backward reprojection error");
  visit("max_depth_diff", o.max_depth_diff, "relative depth difference");
  visit("max_normal_error", o.max_normal_error, "degrees between normals");
  visit("input_type", o.input_type, "which maps to fuse: geometric | photometric");
  visit("max_image_size", o.max_image_size, "informational; the maps carry their own size");
  visit("sky", o.sky,
        "remove (pixels of sky: smooth, sky-coloured, open to the top of the image, without sparse "
        "points, make no point) | keep");
}

// One view's inputs to fusion, at the maps' resolution.
struct FusionView {
  Camera camera;                 // scaled to the maps' size
  DenseMap depth;                // 1 channel
  DenseMap normal;               // 3 channels, camera frame
  std::vector<uint8_t> rgb;      // width * height * 3, may be empty (grey points)
  size_t sky_pixels = 0;         // pixels of the sky mask, their depth set to 0 (FusionOptions::sky)
};

// Pure fusion over in-memory maps: problems[i].srcs name the sources of view i.
PointCloud FuseDepthMaps(const std::vector<FusionView>& views, const std::vector<Problem>& problems,
                         const FusionOptions& options);

// Keeps the points inside the axis-aligned box [min, max] (with their normals, colours, views).
void CropToBox(PointCloud* cloud, const Eigen::Vector3f& min, const Eigen::Vector3f& max);

struct FusionReport {
  size_t num_points = 0;
  // The support plane test of the cropped cloud (workspace.support_plane); `tested` is false
  // without a region of interest or when fusion was skipped (resume).
  bool support_plane_tested = false;
  SupportPlane support_plane;
  size_t sky_pixels = 0;         // map pixels in the views' sky masks (one-process fusion)
  int sky_views = 0;             // views with a sky mask
  double seconds = 0;
  std::string path;
  std::string digest;   // of the digest record of fused.ply (FusionRecord)
  bool reused = false;  // resume: fused.ply existed with this run's record
  std::string stale;    // resume: what differed from the record of the fused.ply found, or ""
};

// The digest record of fused.ply (sdmvs/util/digest.h): the fusion options, the region of
// interest and support-plane mode, and per view its image, camera, sources and the record of
// the maps fused (or their bytes, for maps another tool wrote).
DigestRecord FusionRecord(const Workspace& workspace, const FusionOptions& options);

// Host bytes RunFusion needs at most: it holds every view's depth, normal and colour maps and
// the growing cloud in memory (the cloud bounded by pixels / (min_consistent + 1) points).
uint64_t EstimateFusionHostBytes(const Workspace& workspace, const FusionOptions& options);

// Throws Error when the maps and images fusion holds in one process (every view's) exceed
// AvailableHostBytes (sdmvs/util/process_memory.h): such a run would be killed half way by the
// kernel's out-of-memory killer. The message names the --max_image_size that fits about.
// RunFusion calls it before reading any map, `sdmvs run` before the depth stage.
void CheckFusionHostMemory(const Workspace& workspace);

// Reads the workspace's maps, fuses, writes <output>/fused.ply and fused.ply.vis (atomic; the
// .vis first), then fused.ply.digest. Resume skips fusion when fused.ply, a .vis with its point
// count and a digest record equal to FusionRecord are there.
FusionReport RunFusion(const Workspace& workspace, const FusionOptions& options, bool overwrite);

class Cluster;
// The same across the ranks of `cluster` (sdmvs/dist/cluster.h), byte-identical: the
// candidates of each reference view (fusion_candidates.h) are found on any rank and handed over
// through <output>/stereo/fusion/; rank 0 merges them in view order and writes the cloud. Every
// rank must call it with the same arguments; the report is rank 0's.
FusionReport RunFusion(const Workspace& workspace, const FusionOptions& options, bool overwrite,
                       Cluster& cluster);

}  // namespace sdmvs
