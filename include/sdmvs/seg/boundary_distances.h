// Boundary distances (DESIGN.md §3.2): per pixel of a label map, how far its instance reaches
// to the left, right, up and down. The deformed patch (§3.3) and the deformed propagation
// branches (§3.6) are shaped by them.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "sdmvs/seg/instance_masks.h"

namespace sdmvs {

constexpr int kBoundaryDistanceCap = 255;

// Per pixel (row-major) {d_l, d_r, d_u, d_d}: the number of consecutive pixels with the same
// label to the left / right / up / down, not counting the pixel itself, stopping at the map's
// border, capped at 255. Label 0 is a label like any other.
using BoundaryDistanceMap = std::vector<std::array<uint8_t, 4>>;

// The scalar computation, and the C++ twin of kernels/boundary.cl (bit-exact: the same two
// passes per row and per column, the run length carried from the neighbour and capped, so the
// cap applies exactly as on the device). The kernel's host side is
// src/mvs/depth/boundary_kernel.h.
BoundaryDistanceMap BoundaryDistancesReference(const LabelMap& map);

// The same on raw arrays: labels width * height, row-major; distances width * height * 4 bytes,
// per pixel (d_l, d_r, d_u, d_d) like the kernel's uchar4 (x, y, z, w).
void BoundaryDistances(const uint16_t* labels, int width, int height, uint8_t* distances);

}  // namespace sdmvs
