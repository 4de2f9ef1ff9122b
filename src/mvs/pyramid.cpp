#include "mvs/pyramid.h"

#include <algorithm>

namespace sdmvs {

Pyramid BuildPyramid(const float* gray, int width, int height, int num_levels) {
  Pyramid p;
  size_t total = 0;
  for (int l = 0; l < num_levels; ++l) {
    PyramidLevel level;
    level.width = std::max(1, width >> l);
    level.height = std::max(1, height >> l);
    level.offset = total;
    total += static_cast<size_t>(level.width) * level.height;
    p.levels.push_back(level);
  }
  p.data.resize(total);
  std::copy(gray, gray + static_cast<size_t>(width) * height, p.data.begin());
  for (int l = 1; l < num_levels; ++l) {
    const PyramidLevel& src = p.levels[l - 1];
    const PyramidLevel& dst = p.levels[l];
    const float* in = p.data.data() + src.offset;
    float* out = p.data.data() + dst.offset;
    for (int y = 0; y < dst.height; ++y) {
      const int y0 = std::min(2 * y, src.height - 1), y1 = std::min(2 * y + 1, src.height - 1);
      for (int x = 0; x < dst.width; ++x) {
        const int x0 = std::min(2 * x, src.width - 1), x1 = std::min(2 * x + 1, src.width - 1);
        out[y * dst.width + x] = 0.25f * (in[y0 * src.width + x0] + in[y0 * src.width + x1] +
                                          in[y1 * src.width + x0] + in[y1 * src.width + x1]);
      }
    }
  }
  return p;
}

}  // namespace sdmvs
