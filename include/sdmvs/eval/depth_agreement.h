// Agreement of two runs' depth maps of the same views (the cross-device criteria of DESIGN §6):
// of the pixels valid (depth > 0) in both, the share whose depths agree within a relative
// tolerance; and of all pixels, the share whose validity differs.
#pragma once
#include <cstddef>

#include "sdmvs/core/dense_map.h"

namespace sdmvs {

struct DepthAgreement {
  size_t pixels = 0;            // all pixels compared
  size_t valid_a = 0;           // depth > 0 in the first map
  size_t valid_b = 0;
  size_t valid_both = 0;
  size_t within = 0;            // valid in both and |a - b| <= tolerance * max(a, b)
  size_t validity_differs = 0;  // valid in exactly one map
  double max_rel_diff = 0;      // over the pixels valid in both

  double WithinShare() const { return valid_both ? static_cast<double>(within) / valid_both : 1.0; }
  double ValidityDiffShare() const { return pixels ? static_cast<double>(validity_differs) / pixels : 0.0; }
  void Add(const DepthAgreement& other);  // pools counts (max of the maxima)
};

// Throws Error when the maps differ in size or are not single-channel.
DepthAgreement CompareDepthMaps(const DenseMap& a, const DenseMap& b, double relative_tolerance);

}  // namespace sdmvs
