// The digest records of the depth stage's outputs (sdmvs/util/digest.h): one per view pass,
// stored beside the pass's commit record (stereo/intermediate/<name>.pass<p>.bin.digest), and
// the same record beside the user-facing maps it wrote (Workspace::MapsRecordName). A pass's
// record names the view and its sources (image digests, cameras, poses, depth range), the
// PatchMatch options and, for the passes after the first, the records of the previous pass of
// the view and its sources, so a changed image or option reaches every later pass.
#pragma once
#include <string>
#include <vector>

#include "sdmvs/io/workspace.h"
#include "sdmvs/mvs/depth/patch_match_options.h"
#include "sdmvs/seg/instance_masks.h"
#include "sdmvs/util/digest.h"

namespace sdmvs {

class PassRecords {
 public:
  // `options` with photometric_scale and deformed_offset resolved (ResolvePhotometricScale,
  // ResolveDeformedOffset); records for passes 0..options.num_geom_passes of every view.
  PassRecords(const Workspace& ws, const PatchMatchOptions& options,
              const SegmentationOptions& segmentation);

  const DigestRecord& Get(int view, int pass) const { return records_[view][pass]; }

 private:
  std::vector<std::vector<DigestRecord>> records_;  // [view][pass]
};

}  // namespace sdmvs
