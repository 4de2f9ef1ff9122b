// Boundary distances on the CPU: the twin of kernels/boundary.cl.
#include "sdmvs/seg/boundary_distances.h"

#include <algorithm>
#include <cstddef>
#include <string>

#include "sdmvs/core/error.h"

namespace sdmvs {

static_assert(sizeof(std::array<uint8_t, 4>) == 4, "BoundaryDistanceMap must be packed uchar4");

BoundaryDistanceMap BoundaryDistancesReference(const LabelMap& map) {
  Require(map.width > 0 && map.height > 0 &&
              map.labels.size() == static_cast<size_t>(map.width) * map.height,
          "boundary distances: label map of " + std::to_string(map.width) + "x" +
              std::to_string(map.height) + " with " + std::to_string(map.labels.size()) + " labels");
  BoundaryDistanceMap distances(map.labels.size());
  BoundaryDistances(map.labels.data(), map.width, map.height, distances.front().data());
  return distances;
}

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

}  // namespace sdmvs
