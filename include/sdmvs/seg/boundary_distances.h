// Boundary distances (DESIGN.md §3.2): per pixel of a label map, how far its instance reaches
// to the left, right, up and down. The deformed patch (§3.3) and the deformed propagation
// branches (§3.6) are shaped by them.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "sdmvs/seg/instance_masks.h"

namespace sdmvs {
namespace ocl {
class ClContext;
}

// Per pixel (row-major) {d_l, d_r, d_u, d_d}: the number of consecutive pixels with the same
// label to the left / right / up / down, not counting the pixel itself, stopping at the map's
// border, capped at 255. Label 0 is a label like any other.
using BoundaryDistanceMap = std::vector<std::array<uint8_t, 4>>;

// Scalar C++ computation (the twin of kernels/boundary.cl, src/mvs/reference/boundary_reference).
BoundaryDistanceMap BoundaryDistancesReference(const LabelMap& map);

// The same on the device of `context` (kernels BoundaryDistancesRows / BoundaryDistancesColumns),
// bit-identical to BoundaryDistancesReference. Throws Error for an empty or inconsistent map and
// for OpenCL failures (naming the kernel).
BoundaryDistanceMap ComputeBoundaryDistances(ocl::ClContext& context, const LabelMap& map);

}  // namespace sdmvs
