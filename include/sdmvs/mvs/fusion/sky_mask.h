// Sky masks for fusion. Multi-view stereo has nothing to match in a sky, yet the sky next to a
// roof takes the roof's depth (the matching window straddles the edge) and isolated sky pixels
// agree by chance, most easily far away where parallax is small: a speckle of sky points along
// roof lines and in the sky survives the consistency test. The sky is told apart by what it
// is, not by its depth: a region of sky-coloured pixels (bright, blue the brightest channel,
// weakly saturated: an overcast or clear sky) that is smooth (no texture, only a gentle
// gradient), open to the top of the frame (reached through such pixels from the top row or the
// upper half of a side column) and
// without sparse support (SfM triangulated no point there: the fill does not cross pixels near
// the view's sparse observations); the mask then grows a few pixels into sky-coloured pixels
// that are not smooth (the sky along an edge, noise). Sky-coloured structure (white markers on a facade, a pale
// wall under the roof) is kept: it is enclosed by other colours, or textured, or carries sparse
// points. Pixels in a view's mask make no fused point, neither as reference nor as source.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace sdmvs {

struct SkyMaskOptions {
  // Sky colour (IsSkyColour). Measured on the Herz-Jesu photos: overcast sky (235,241,253) ..
  // (188,210,251), value >= 0.96; the lit facade stone (173,179,211) at most 0.83.
  double min_value = 0.88;        // HSV value, the brightest channel / 255
  double max_saturation = 0.35;   // HSV saturation
  // Gray levels (0..255, the mean of R, G, B): the largest difference to a 4-neighbour that
  // still counts as smooth. Sky gradients and JPEG noise stay within 2-3 levels per pixel; the
  // facade's stone texture and every edge exceed 8.
  double max_gradient = 6;
  // Pixels (at the maps' resolution) around each sparse observation of the view that are never
  // sky: SfM found structure there.
  int sparse_radius = 2;
  // Pixels (4-connected steps) the mask grows from the smooth sky into sky-coloured pixels that
  // are not smooth: JPEG noise inside the sky, and the sky next to an edge, where the matching
  // window (radius 5) straddles the edge and gives the sky the roof's depth.
  int edge_growth = 6;

  void Check() const;  // throws Error naming the field
};

// True for a sky-like colour: bright, blue the brightest channel (within 10 levels: an
// over-exposed sky is white), weakly saturated.
bool IsSkyColour(const std::array<uint8_t, 3>& rgb, double min_value, double max_saturation);

// The sky mask (1 = sky) of an image of width x height (rgb interleaved, row-major), given the
// view's sparse observations in the same pixel coordinates (continuous, pixel centres at +0.5).
std::vector<uint8_t> SkyMask(int width, int height, const std::vector<uint8_t>& rgb,
                             const std::vector<Eigen::Vector2d>& sparse_pixels,
                             const SkyMaskOptions& options = SkyMaskOptions());

}  // namespace sdmvs
