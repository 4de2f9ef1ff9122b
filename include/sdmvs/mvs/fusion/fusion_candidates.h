// Fusion in two phases, so that the expensive half runs as one task per reference view on any
// rank of an MPI job while the result stays byte-identical to FuseDepthMaps, whose
// consumed-pixel marks make the reference views depend on each other in order:
//  1. FindFusionCandidates(ref): every reference pixel of `ref` with its agreeing source
//     pixels, tested as if no pixel were consumed yet. Consuming can only remove agreements,
//     so pixels with fewer than min_consistent agreeing sources are dropped already here.
//  2. FusionMerger::Add(candidates) for ref = 0, 1, 2, ...: replays FuseDepthMaps' marks (a
//     consumed reference pixel is skipped, consumed source pixels are dropped) and fuses the
//     rest with the same arithmetic. It needs one byte per map pixel of all views plus one
//     view's candidates at a time (28 bytes per candidate pixel and per agreeing source), not
//     every map in memory.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sdmvs/io/ply.h"
#include "sdmvs/mvs/fusion/fusion.h"

namespace sdmvs {

struct FusionCandidates {
  // One agreeing source pixel. Depth and normal are the map's float values: the merge derives
  // the world point and normal from them with the same code as FuseDepthMaps (fusion_rule.h).
  struct Source {
    uint32_t view = 0;
    uint32_t pixel = 0;  // y * width + x in the source's maps
    float depth = 0;
    std::array<float, 3> normal{};  // camera frame, as in the normal map
    std::array<uint8_t, 3> rgb{};
    bool has_rgb = false;  // the source view has colours
  };
  // One reference pixel with at least min_consistent agreeing sources.
  struct Pixel {
    uint32_t pixel = 0;  // y * width + x in the reference's maps
    float depth = 0;
    std::array<float, 3> normal{};
    std::array<uint8_t, 3> rgb{};
    bool has_rgb = false;
    uint32_t num_sources = 0;  // its entries in `sources`, following the previous pixel's
  };
  uint32_t ref = 0;
  int width = 0;  // of the reference's maps; 0 for a view without maps
  int height = 0;
  std::vector<Pixel> pixels;    // in pixel order
  std::vector<Source> sources;  // per pixel, in the order of the view's source list
};

// Where a view's maps sit, as the merge needs it: the camera scaled to the maps' size.
struct FusionMapFrame {
  Camera camera;
  int width = 0;  // 0: the view has no maps
  int height = 0;
};

// Phase 1 for reference view `ref`. views[i] may be null except for `ref` and its sources
// (problems[ref].srcs); an empty depth map marks a view without maps.
FusionCandidates FindFusionCandidates(const std::vector<const FusionView*>& views,
                                      const std::vector<Problem>& problems,
                                      const FusionOptions& options, int ref);

// Binary files for handing candidates from rank to rank through the shared workspace.
void WriteFusionCandidates(const std::string& path, const FusionCandidates& candidates);  // atomic
FusionCandidates ReadFusionCandidates(const std::string& path);  // throws Error naming path

// Phase 2.
class FusionMerger {
 public:
  // frames[i]: view i's maps (width 0 for a view without maps).
  FusionMerger(const std::vector<FusionMapFrame>& frames, const FusionOptions& options);
  // Candidates of view `ref`; call for every view, in increasing ref order.
  void Add(const FusionCandidates& candidates);
  // The fused cloud (points, normals, colours, visibility), as FuseDepthMaps makes it.
  PointCloud Take();

 private:
  std::vector<FusionMapFrame> frames_;
  std::vector<std::vector<uint8_t>> consumed_;
  int min_consistent_;
  int next_ref_ = 0;
  PointCloud cloud_;
};

}  // namespace sdmvs
