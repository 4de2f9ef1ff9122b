#include "mvs/reference/terms_reference.h"

#include <algorithm>

namespace sdmvs::reference {

std::array<float, 3> CostTermsAt(const ProblemView& pb, int x, int y, const Vec4& plane, uint32_t bits) {
  const RefPatch patch = BuildRefPatch(pb, x, y);
  float ms = 0.0f, rp = 0.0f, pc = 0.0f;
  int n = 0;
  for (int j = 0; j < pb.num_sources; ++j) {
    if (bits != 0u && !((bits >> j) & 1u)) continue;
    ms += SourceCost(pb, patch, x, y, plane, j);
    if (pb.geometric) rp += SourceGeometricCost(pb, x, y, plane, j);
    pc += SourcePhotoConsistency(pb, x, y, plane, j);
    ++n;
  }
  const float inv = 1.0f / static_cast<float>(std::max(n, 1));
  return {ms * inv, rp * inv, pc * inv};
}

}  // namespace sdmvs::reference
