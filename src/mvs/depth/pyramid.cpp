#include "mvs/depth/pyramid.h"

#include <algorithm>

namespace sdmvs {

std::vector<PyramidLevel> PyramidLevels(int width, int height, int num_levels) {
  std::vector<PyramidLevel> levels;
  size_t total = 0;
  for (int l = 0; l < num_levels; ++l) {
    PyramidLevel level;
    level.width = std::max(1, width >> l);
    level.height = std::max(1, height >> l);
    level.offset = total;
    total += static_cast<size_t>(level.width) * level.height;
    levels.push_back(level);
  }
  return levels;
}

size_t PyramidFloats(int width, int height, int num_levels) {
  const std::vector<PyramidLevel> levels = PyramidLevels(width, height, num_levels);
  return levels.empty() ? 0 : levels.back().offset + static_cast<size_t>(levels.back().width) * levels.back().height;
}

Pyramid BuildPyramid(const float* gray, int width, int height, int num_levels) {
  Pyramid p;
  p.levels = PyramidLevels(width, height, num_levels);
  p.data.resize(PyramidFloats(width, height, num_levels));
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
