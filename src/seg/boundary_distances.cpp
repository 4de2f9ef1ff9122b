// BoundaryDistancesReference: the public face of the scalar twin in src/mvs/reference.
#include "sdmvs/seg/boundary_distances.h"

#include <string>

#include "mvs/reference/boundary_reference.h"
#include "sdmvs/core/error.h"

namespace sdmvs {

static_assert(sizeof(std::array<uint8_t, 4>) == 4, "BoundaryDistanceMap must be packed uchar4");

BoundaryDistanceMap BoundaryDistancesReference(const LabelMap& map) {
  Require(map.width > 0 && map.height > 0 &&
              map.labels.size() == static_cast<size_t>(map.width) * map.height,
          "boundary distances: label map of " + std::to_string(map.width) + "x" +
              std::to_string(map.height) + " with " + std::to_string(map.labels.size()) + " labels");
  BoundaryDistanceMap distances(map.labels.size());
  reference::BoundaryDistances(map.labels.data(), map.width, map.height, distances.front().data());
  return distances;
}

}  // namespace sdmvs
