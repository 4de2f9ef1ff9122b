// Scalar C++ twin of kernels/boundary.cl (DESIGN §3.2): per pixel, the number of consecutive
// pixels with its label to the left, right, above and below, not counting the pixel, stopping
// at the map's border, capped at kBoundaryDistanceCap. Bit-exact with the kernel.
#pragma once
#include <cstdint>

namespace sdmvs::reference {

constexpr int kBoundaryDistanceCap = 255;

// labels: width * height, row-major. distances: width * height * 4 bytes, per pixel
// (d_l, d_r, d_u, d_d) like the kernel's uchar4 (x, y, z, w).
void BoundaryDistances(const uint16_t* labels, int width, int height, uint8_t* distances);

}  // namespace sdmvs::reference
