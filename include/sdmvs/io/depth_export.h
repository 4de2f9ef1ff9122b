// Depth, normal and cost maps exported for other tools: 16-bit PNG depth (value = depth *
// scale, 0 = invalid), PFM and NumPy .npy float32 (0 = invalid), and colour-mapped PNG
// previews (depth and cost through a colour map, normals as (n * 0.5 + 0.5) -> RGB; invalid
// pixels black). Every file is written atomically.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "sdmvs/core/dense_map.h"

namespace sdmvs {

// png16: each pixel = round(depth * scale), 0 where depth is invalid; a depth whose value
// would exceed 65535 is written as 0 and counted in the return value (pixels clipped).
int WriteDepthPng16(const std::string& path, const DenseMap& depth, double scale);
// The largest power of ten s with max_depth * s <= 65535 (0.001 .. 1e9).
double AutoPng16Scale(double max_depth);
// PFM: 1 channel -> "Pf", 3 channels -> "PF" (RGB = channels 0,1,2), little-endian, rows
// bottom-to-top as the format requires.
void WritePfm(const std::string& path, const DenseMap& map);
// NumPy .npy v1.0, '<f4', C order, shape (H, W) or (H, W, C) with channels interleaved.
void WriteNpy(const std::string& path, const DenseMap& map);

struct PreviewOptions {
  std::string colormap = "turbo";   // turbo | jet | viridis | inferno | gray
  double depth_low_percentile = 2;  // percent: valid depths at or below map to the first colour
  double depth_high_percentile = 98;  // percent: valid depths at or above map to the last
  double cost_min = 0;              // cost units (1 - NCC): the first colour
  double cost_max = 2;              // cost units: the last colour

  void Check() const;
  void Print() const;
};

// 8-bit colour PNG previews, as PNG file bytes or written to `path`.
std::vector<uint8_t> EncodeDepthPreview(const DenseMap& depth, const PreviewOptions& options);
std::vector<uint8_t> EncodeNormalPreview(const DenseMap& normal);
void WriteDepthPreview(const std::string& path, const DenseMap& depth, const PreviewOptions& options);
void WriteNormalPreview(const std::string& path, const DenseMap& normal);
void WriteCostPreview(const std::string& path, const DenseMap& cost, const PreviewOptions& options);

// Previews of one view's maps under <stereo_root>/previews/<name>.{depth,normal,cost}.png;
// an empty map is skipped. Called by the depth stage after each view.
void WriteViewPreviews(const std::string& stereo_root, const std::string& name,
                       const DenseMap& depth, const DenseMap& normal, const DenseMap& cost,
                       const PreviewOptions& options = PreviewOptions());

struct ExportDepthOptions {
  std::vector<std::string> formats = {"png16"};  // any of png16, pfm, npy, preview
  std::vector<std::string> maps = {"depth"};     // any of depth, normal, cost (png16: depth only)
  std::string kind = "geometric";   // geometric | photometric: which maps to export
  std::string output_path;          // folder; "" = <output_root>/stereo/export
  double png16_scale = 0;           // png value per scene unit; 0 = AutoPng16Scale over all views
  PreviewOptions preview;

  void Check() const;   // throws Error naming the option
  void Print() const;
};

struct ExportDepthReport {
  int views = 0;
  int files = 0;
  double png16_scale = 0;           // the scale used (also in <output>/png16_scale.txt)
  int clipped_pixels = 0;
  std::string output_path;
};

// Exports every map <output_root>/stereo/{depth,normal,cost}_maps/*.<kind>.bin found (output
// files named after the map: <output>/<image name>.<map>.<ext>, previews .<map>.png).
// output_root "" = workspace. Throws Error when there is no map of the kind.
ExportDepthReport RunExportDepth(const std::string& workspace, const ExportDepthOptions& options,
                                 const std::string& output_root = "");

}  // namespace sdmvs
