// Twin of kernels/boundary.cl: the same two passes per row and per column, with the run length
// carried from the neighbour and capped, so the cap is applied exactly as on the device.
#include "mvs/reference/boundary_reference.h"

#include <algorithm>
#include <cstddef>

namespace sdmvs::reference {

void BoundaryDistances(const uint16_t* labels, int width, int height, uint8_t* distances) {
  auto at = [width](int x, int y) { return static_cast<size_t>(y) * width + x; };
  for (int y = 0; y < height; ++y) {
    int run = 0;
    for (int x = 0; x < width; ++x) {
      run = (x > 0 && labels[at(x - 1, y)] == labels[at(x, y)]) ? std::min(run + 1, kBoundaryDistanceCap) : 0;
      distances[4 * at(x, y) + 0] = static_cast<uint8_t>(run);
    }
    run = 0;
    for (int x = width - 1; x >= 0; --x) {
      run = (x < width - 1 && labels[at(x + 1, y)] == labels[at(x, y)]) ? std::min(run + 1, kBoundaryDistanceCap) : 0;
      distances[4 * at(x, y) + 1] = static_cast<uint8_t>(run);
    }
  }
  for (int x = 0; x < width; ++x) {
    int run = 0;
    for (int y = 0; y < height; ++y) {
      run = (y > 0 && labels[at(x, y - 1)] == labels[at(x, y)]) ? std::min(run + 1, kBoundaryDistanceCap) : 0;
      distances[4 * at(x, y) + 2] = static_cast<uint8_t>(run);
    }
    run = 0;
    for (int y = height - 1; y >= 0; --y) {
      run = (y < height - 1 && labels[at(x, y + 1)] == labels[at(x, y)]) ? std::min(run + 1, kBoundaryDistanceCap) : 0;
      distances[4 * at(x, y) + 3] = static_cast<uint8_t>(run);
    }
  }
}

}  // namespace sdmvs::reference
