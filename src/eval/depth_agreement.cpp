#include "sdmvs/eval/depth_agreement.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "sdmvs/core/error.h"

namespace sdmvs {

void DepthAgreement::Add(const DepthAgreement& o) {
  pixels += o.pixels;
  valid_a += o.valid_a;
  valid_b += o.valid_b;
  valid_both += o.valid_both;
  within += o.within;
  validity_differs += o.validity_differs;
  max_rel_diff = std::max(max_rel_diff, o.max_rel_diff);
}

DepthAgreement CompareDepthMaps(const DenseMap& a, const DenseMap& b, double tolerance) {
  Require(a.channels == 1 && b.channels == 1, "CompareDepthMaps: depth maps must have one channel");
  Require(a.width == b.width && a.height == b.height,
          "CompareDepthMaps: maps of " + std::to_string(a.width) + "x" + std::to_string(a.height) +
              " and " + std::to_string(b.width) + "x" + std::to_string(b.height) + " differ in size");
  DepthAgreement r;
  r.pixels = a.data.size();
  for (size_t i = 0; i < a.data.size(); ++i) {
    const double da = a.data[i], db = b.data[i];
    const bool va = std::isfinite(da) && da > 0, vb = std::isfinite(db) && db > 0;
    r.valid_a += va;
    r.valid_b += vb;
    if (va != vb) ++r.validity_differs;
    if (!(va && vb)) continue;
    ++r.valid_both;
    const double rel = std::fabs(da - db) / std::max(da, db);
    r.max_rel_diff = std::max(r.max_rel_diff, rel);
    if (rel <= tolerance) ++r.within;
  }
  return r;
}

}  // namespace sdmvs
