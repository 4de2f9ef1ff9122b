// The bytes one PatchMatch pass hands to its compute device (DESIGN §3.1): the image pyramids
// of the reference and the sources back to back, the view table, the source camera blocks,
// the sources' depth maps, the reference's instance labels of every level
// and the previous pass's depth and normals. Built once on the host by PackProblem; the OpenCL
// driver (patch_match_steps.h) uploads these arrays as they are, and the scalar C++ reference
// (reference/patch_match_reference.h) reads the very same arrays, so both start from
// identical inputs.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sdmvs/mvs/depth/patch_match.h"
#include "sdmvs/mvs/depth/patch_match_options.h"

namespace sdmvs {

constexpr int kViewInfoStride = 12;  // kernels/cost.cl VIEW_INFO_STRIDE
constexpr int kViewInfoExtra = 9;    // kernels/cost.cl VIEW_INFO_EXTRA
constexpr int kMaxLevels = 3;        // pyramid levels the kernels read at most
// Rounds of the spherical refinement (kernels/refine.cl SPHERICAL_ROUNDS); round i reads the
// deformed patch of level kSphericalRounds - i.
constexpr int kSphericalRounds = 3;

// Keys of the RNG streams: pass, iteration and colour never collide for < 512 iterations.
// The init kernel of a pass uses RngIteration(pass, 0, 0) - 1.
uint32_t RngIteration(int pass, int iteration, int color);

// Pyramid levels whose boundary distances the kernels read (0 without instance masks): the
// deformed cost window's levels, the deformed propagation's, and with the spherical
// refinement every level its depth interval's patch comes from.
int BoundaryLevels(const PatchMatchOptions& options);

struct PackedProblem {
  std::string view;          // "view <id>", for error messages
  uint32_t view_id = 0;      // RNG key
  int pass = 0;              // RNG key: 0 photometric, 1.. geometric
  int width = 0, height = 0;  // reference, level 0
  int num_sources = 0;
  std::array<float, 4> K = {1, 1, 0, 0};  // reference fx, fy, cx, cy
  bool geometric = false;
  float depth_min = 0, depth_max = 0;     // scene units
  // Weights (w_ms, w_rp, w_pc) the pass starts with (the input's, else the options').
  std::array<float, 3> weights = {1, 0, 0};
  bool m_step = false;           // EM: re-choose the weights on the init hypotheses first
  // The M-step keeps every source's C_ms (one scoring of the init hypotheses, not three);
  // PatchMatch::Run turns it off when that buffer would not fit (PatchMatchPassShape::FitToBudget).
  bool keep_source_costs = false;

  // View table: (1 + num_sources) blocks of kViewInfoStride ints; per level l, [3l] width,
  // [3l + 1] height, [3l + 2] offset into `images`; [9] a source's offset into `depths`, and
  // in the reference's block [9 + l] the offset of level l's labels / boundary distances.
  std::vector<int> info;
  std::vector<float> images;      // every level of every view, back to back, + 1 tail float
  std::vector<float> params;      // num_sources blocks of kSourceParamStride
  std::vector<float> depths;      // sources' depth maps (geometric passes), >= 1 float
  bool photo_consistency = false;  // C_pc is computed: w_pc > 0 or an M-step
  bool use_init = false;
  std::vector<float> init_depth;   // width * height when use_init, else 1 float
  std::vector<float> init_normal;  // 3 planes of width * height when use_init, else 3 floats
  // Planar prior (options.planar_prior): per pixel (nx, ny, nz, depth), depth 0 = none; all
  // zero when the input has no prior; 4 zeros without the option.
  std::vector<float> prior;
  // Instance labels of every boundary level back to back (>= 1 element), and their geometry.
  int boundary_levels = 0;
  std::vector<uint16_t> labels;
  std::array<int, 3> boundary_width = {1, 1, 1};
  std::array<int, 3> boundary_height = {1, 1, 1};
  std::array<int, 3> boundary_offset = {0, 0, 0};

  size_t num_pixels() const { return static_cast<size_t>(width) * height; }
};

// Checks the input (sources 1..32, depth range, sizes of maps and labels) and packs it; throws
// Error naming the view and the knob to change.
PackedProblem PackProblem(const PatchMatchInput& input, const PatchMatchOptions& options);

}  // namespace sdmvs
