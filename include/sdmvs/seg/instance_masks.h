// Instance masks (DESIGN.md §2, §3.1): per view a label map whose labels separate the scene's
// instances, so that patches and propagation branches can stop at instance boundaries. The map
// comes from a user-supplied mask (masks/<image name>.png, e.g. made offline with Segment
// Anything, see docs/masks.md) or from a built-in segmentation (OpenCV ximgproc graph-based
// segmentation or SLIC superpixels), so the whole method always runs.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "sdmvs/core/image.h"
#include "sdmvs/core/model.h"

namespace sdmvs {

struct SegmentationOptions {
  // Where the label maps come from (--segmentation):
  //   auto  - masks/<image name>.png when one exists for every view, else graph;
  //   sam   - masks are required; a missing one is an error naming the expected path;
  //   graph - Felzenszwalb-Huttenlocher graph segmentation (ximgproc);
  //   slic  - SLIC superpixels (ximgproc) in CIELab;
  //   none  - one label for the whole image (patches stay square, as in ACMMP).
  std::string method = "auto";

  // Linear contrast stretch of the image (1st..99th gray percentile to 0..255) before the
  // built-in segmentations, so that their colour thresholds mean the same on dark and bright
  // images (the walnut scene is mostly below gray 80).
  bool contrast_stretch = true;

  // Built-in segmentations: a segment most of whose pixels lie on a run of at most this many
  // pixels in x or y (a strip along an edge, left by the graph method's pre-blur of a crisp
  // edge) is dissolved into its neighbours by colour. 0 = keep strips.
  int thin_segment_width = 3;  // pixels

  // Graph segmentation. Defaults measured on Middlebury temple (640x480) and Art (695x555)
  // and the walnut (1280x1024); docs/masks.md lists the numbers.
  double graph_sigma = 0.8;  // pixels: Gaussian pre-smoothing
  double graph_k = 500;      // gray levels x pixels: larger = fewer, larger segments. Not
                             // scaled with the image size: with min_size a share of the
                             // pixels, the segment count stayed stable at k fixed from 0.25x to
                             // full size, while k scaled with the area over-segmented the small
                             // images (Art at 0.5x, no stretch: 106 segments
                             // with k scaled to 125, 42 with k = 500).
  double graph_min_size = 0.002;  // share of the image's pixels (0.002 = 0.2 %): smaller
                                  // segments are merged into a neighbour

  // SLIC superpixels. They tile the image into cells of about region_size^2 pixels that
  // snap to strong edges, so they also cut objects into cells: prefer graph.
  int slic_region_size = 80;  // pixels: cell side
  double slic_ruler = 30;     // compactness: smaller follows colour edges more closely
  int slic_iterations = 10;   // k-means iterations

  void Check() const;  // throws Error naming the option (--segmentation, --Segmentation.<field>)
  void Print() const;  // to stdout, one "  name = value" line per field
};

// Calls visit(name, field, help) for every field but `method` (the CLI spells that one
// --segmentation): the --Segmentation.<name> flags and the [Segmentation] INI keys.
template <typename Options, typename Visitor>
void VisitSegmentationOptions(Options& o, Visitor&& visit) {
  visit("contrast_stretch", o.contrast_stretch, "stretch the 1st..99th gray percentile before segmenting (true | false)");
  visit("thin_segment_width", o.thin_segment_width, "pixels: edge strips this thin are merged into a neighbour");
  visit("graph_sigma", o.graph_sigma, "pixels: Gaussian pre-smoothing of the graph segmentation");
  visit("graph_k", o.graph_k, "graph segmentation threshold: larger = fewer, larger segments");
  visit("graph_min_size", o.graph_min_size, "share of the pixels: smaller segments are merged");
  visit("slic_region_size", o.slic_region_size, "pixels: SLIC cell side");
  visit("slic_ruler", o.slic_ruler, "SLIC compactness");
  visit("slic_iterations", o.slic_iterations, "SLIC k-means iterations");
}

// A label per pixel; 0 = unlabelled (a label like any other for boundary distances).
struct LabelMap {
  int width = 0;
  int height = 0;
  std::vector<uint16_t> labels;  // width * height, row-major

  uint16_t at(int x, int y) const { return labels[static_cast<size_t>(y) * width + x]; }
};

// Number of distinct labels in `map` (0 counts when present).
int CountLabels(const LabelMap& map);

// Reads a label image: an 8- or 16-bit single-channel PNG whose values are the labels (a second,
// alpha channel is ignored), or a 3- or 4-channel image whose colours (alpha ignored; palette
// PNGs by colour) are instances: black stays 0 (unlabelled), the other colours become 1..n in
// increasing packed-RGB order. When expected_width and expected_height are > 0 the mask must
// have that size, else Error("mask '<path>' is 320x240 but image '<image_name>' is 640x480");
// 0 accepts any size. A missing, unreadable or non-integer image throws Error naming `path`.
LabelMap LoadInstanceMask(const std::string& path, int expected_width, int expected_height,
                          const std::string& image_name = "");

// Built-in segmentation of `image` (method graph, slic or none; auto/sam throw) at the
// image's resolution. Labels are 1..n, every pixel labelled; more than 65535 segments throws
// Error naming the option to raise.
LabelMap SegmentImage(const Image& image, const SegmentationOptions& options);

// Mask file candidates of `view_name`, in the order they are looked for:
// <root>/masks/<view_name>.png (COLMAP's mask_path convention, "x.jpg" -> "masks/x.jpg.png";
// what sdmvs-synth writes), then <root>/masks/<view_name without its extension>.png
// ("masks/x.png"). A view_name with '/' names a subfolder of masks/.
std::vector<std::string> InstanceMaskCandidates(const std::string& workspace_root,
                                                const std::string& view_name);
// The first candidate that exists, or "" when none does.
std::string FindInstanceMask(const std::string& workspace_root, const std::string& view_name);

// The method that options.method stands for on this workspace: auto becomes "sam" when every
// view has a mask file and "graph" otherwise; other methods are returned unchanged. Call it
// once per workspace so that all views are treated alike.
std::string ResolveSegmentationMethod(const std::string& workspace_root,
                                      const std::vector<View>& views,
                                      const SegmentationOptions& options);

// The label map of `view` at the working resolution (image_at_working_resolution's size).
// sam: loads the view's mask (missing -> Error naming the expected path). auto: loads it when it
// exists, else segments (per view; see ResolveSegmentationMethod for the all-views rule).
// A loaded mask may have any size with the image's aspect ratio (within one pixel of rounding,
// so a full-resolution mask fits an image downscaled by --max_image_size); it is resampled by
// nearest neighbour. Another aspect ratio throws Error naming the mask and the image.
// graph / slic / none: SegmentImage(image_at_working_resolution).
LabelMap InstanceMaskForView(const std::string& workspace_root, const View& view,
                             const Image& image_at_working_resolution,
                             const SegmentationOptions& options);

// Reads only the header of `view`'s mask and throws the Error that InstanceMaskForView would
// throw for a missing mask (when `required`, i.e. --segmentation sam), a mask of the wrong
// aspect ratio or an unreadable or truncated file, so that a run can stop before any work.
// view.camera is the working size.
void CheckInstanceMask(const std::string& workspace_root, const View& view, bool required);

// Nearest-neighbour resampling to new_width x new_height (both > 0, larger or smaller):
// output pixel x reads source pixel floor((x + 0.5) * width / new_width), likewise for y.
LabelMap ResampleLabels(const LabelMap& map, int new_width, int new_height);

// ResampleLabels for pyramid levels (new size <= old size; throws Error otherwise). Level l of
// a W x H map is floor(W / 2^l) x floor(H / 2^l), made from level 0 directly.
LabelMap DownsampleLabels(const LabelMap& map, int new_width, int new_height);

// Levels 0..num_levels-1 of `level0` as above (each side at least 1 pixel).
std::vector<LabelMap> LabelPyramid(const LabelMap& level0, int num_levels);

}  // namespace sdmvs
