// What one PatchMatch pass of one view reads from a workspace (DESIGN §3.8): the gray images at
// the working resolution, the reference's instance masks (deformed patch / propagation), the
// reliable pixels of the EM M-step, and the previous pass's maps of the view and its sources.
// Loaded on demand into caches bounded by view count, so that a rank's host memory stays
// bounded however many views it computes. The depth stage builds every pass's input here (one
// PassInputs per rank); the cross-device suite uses the same inputs to run single kernels on
// two devices.
#pragma once
#include <algorithm>
#include <array>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "sdmvs/core/image.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/patch_match.h"
#include "sdmvs/mvs/em/reliable_pixels.h"
#include "sdmvs/seg/instance_masks.h"

namespace sdmvs {

// <output>/stereo/intermediate/<name>.pass<p>.bin: the 5-channel maps (depth, normal, cost)
// of pass p.
std::string IntermediateMapPath(const Workspace& ws, int view, int pass);

// <output>/stereo/intermediate/<name>.prior.bin: the planar prior of the view (4 channels
// depth, nx, ny, nz; --PatchMatch.planar_prior), written by its photometric pass before the
// pass's maps, read by its geometric passes.
std::string PriorMapPath(const Workspace& ws, int view);

// The camera `view` runs `pass` at: its working camera, except the photometric pass with
// --PatchMatch.photometric_scale s > 1, which runs on the same camera at 1/s the size (each
// side rounded, at least 1 pixel). PassSize does the same for a working size.
Camera PassCamera(const Workspace& ws, int view, int pass, const PatchMatchOptions& options);
std::array<int, 2> PassSize(int width, int height, int pass, const PatchMatchOptions& options);

// The planar prior at the working size (written at the photometric pass's size, carried up by
// UpsamplePlaneMaps when that is smaller); throws Error naming the file.
DenseMap LoadPriorMap(const Workspace& ws, int view, const PatchMatchOptions& options);

// The image of `view` at the working resolution (its camera's size).
Image LoadViewImage(const Workspace& ws, int view);

// The 5-channel maps of `view` from pass `pass` (at PassCamera's size), carried to `camera`'s
// size by UpsamplePlaneMaps when that is larger; throws Error naming the missing or
// mismatched file.
DenseMap LoadPassMaps(const Workspace& ws, int view, int pass, const PatchMatchOptions& options,
                      const Camera& camera);

// The `capacity` most recently used values, by view index, loaded on demand. One view's input
// needs its reference and its sources at once (1 + max sources entries, the least capacity);
// beyond the capacity the least recently used entry goes. That bounds a rank's host memory
// however many views it computes (an unbounded cache would end up holding every image and map
// of a 1000-view job); a reload gives the same bytes.
template <typename Value>
class RecentViews {
 public:
  RecentViews(size_t capacity, std::function<Value(int)> load)
      : capacity_(std::max<size_t>(1, capacity)), load_(std::move(load)) {}

  const Value& Get(int view) {
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (it->first == view) {
        entries_.splice(entries_.begin(), entries_, it);
        return entries_.front().second;
      }
    }
    entries_.emplace_front(view, load_(view));
    if (entries_.size() > capacity_) entries_.pop_back();
    return entries_.front().second;
  }

 private:
  size_t capacity_;
  std::function<Value(int)> load_;
  std::list<std::pair<int, Value>> entries_;  // most recent first
};

// Entries a cache keeps: two views' worth of reference + sources, so that neighbouring views
// (which share sources) reuse loads.
size_t CacheCapacity(const Workspace& ws);

class PassInputs {
 public:
  // `segmentation.method` is resolved here when the options use instance masks.
  PassInputs(const Workspace& ws, const PatchMatchOptions& options,
             const SegmentationOptions& segmentation);

  // A new pass: the previous pass's maps are read afresh (they were all written by now).
  // Input() starts its pass itself when it differs from the current one.
  void StartPass(int pass);

  // The input of `view` in `pass` (pass > 0 reads the pass - 1 maps of the view and its
  // sources; with --PatchMatch.planar_prior also the view's prior). It points into this
  // object's caches: use it before the next Input().
  PatchMatchInput Input(int view, int pass);

 private:
  const Workspace& ws_;
  const PatchMatchOptions options_;
  SegmentationOptions segmentation_;
  RecentViews<Image> images_;
  RecentViews<Image> coarse_images_;                       // photometric_scale > 1, pass 0
  RecentViews<LabelMap> labels_;                           // reference views' instance masks
  RecentViews<SiftFeatures> sift_;                         // SIFT of the working images (EM)
  std::map<int, std::vector<Eigen::Vector2i>> em_pixels_;  // reliable pixels per view (EM)
  int pass_ = -1;                                          // the pass `previous_` serves
  std::unique_ptr<RecentViews<DenseMap>> previous_;         // the previous pass's maps (references)
  std::unique_ptr<RecentViews<DenseMap>> previous_depths_;  // their depth channel (sources)
  DenseMap prior_;  // the planar prior of the latest Input's view (geometric passes)
  LabelMap coarse_labels_;  // the latest Input's instance masks at the coarse pass's size
};

}  // namespace sdmvs
