// What one PatchMatch pass of one view reads from a workspace (DESIGN §3.8): the gray images at
// the working resolution, the reference's instance masks (deformed patch / propagation), the
// reliable pixels of the EM M-step, and the previous pass's maps of the view and its sources.
// Each is made once and kept. The depth stage builds every pass's input here; the
// cross-device suite uses the same inputs to run single kernels on two devices.
#pragma once
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sdmvs/core/image.h"
#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/patch_match.h"
#include "sdmvs/seg/instance_masks.h"

namespace sdmvs {

// <output>/stereo/intermediate/<name>.pass<p>.bin: the 5-channel maps (depth, normal, cost)
// of pass p.
std::string IntermediateMapPath(const Workspace& ws, int view, int pass);

// Images at the working resolution, loaded once per view.
class ImageCache {
 public:
  explicit ImageCache(const Workspace& ws) : ws_(ws) {}
  const Image& Get(int view);

 private:
  const Workspace& ws_;
  std::map<int, Image> images_;
};

// The 5-channel maps of one pass, read once per view; throws Error naming the missing file.
class PassMapCache {
 public:
  PassMapCache(const Workspace& ws, int pass) : ws_(ws), pass_(pass) {}
  const DenseMap& Get(int view);

 private:
  const Workspace& ws_;
  int pass_;
  std::map<int, DenseMap> maps_;
};

class PassInputs {
 public:
  // `segmentation.method` is resolved here when the options use instance masks.
  PassInputs(const Workspace& ws, const PatchMatchOptions& options, const SegmentationOptions& segmentation);

  // The input of `view` in `pass`; `previous` holds pass - 1 (unused for pass 0). The input
  // points into this object and into `previous`, which must outlive its use.
  PatchMatchInput Input(int view, int pass, PassMapCache* previous);

 private:
  const Workspace& ws_;
  const PatchMatchOptions options_;
  SegmentationOptions segmentation_;
  ImageCache images_;
  std::map<int, LabelMap> labels_;                        // reference views' instance masks
  std::map<int, std::vector<Eigen::Vector2i>> em_pixels_;  // reliable pixels per view (EM)
};

}  // namespace sdmvs
