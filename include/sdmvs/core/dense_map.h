// DenseMap: a W x H x C float32 map stored planar (channel-major, each plane row-major), the
// layout of COLMAP's depth_maps/*.bin and normal_maps/*.bin. Depth 0 means invalid.
#pragma once
#include <cstddef>
#include <vector>

namespace sdmvs {

struct DenseMap {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> data;  // size width * height * channels, planar

  DenseMap() = default;
  DenseMap(int w, int h, int c, float fill = 0.0f)
      : width(w), height(h), channels(c), data(static_cast<size_t>(w) * h * c, fill) {}

  bool Empty() const { return data.empty(); }
  size_t Index(int x, int y, int c = 0) const {
    return (static_cast<size_t>(c) * height + y) * width + x;
  }
  float& At(int x, int y, int c = 0) { return data[Index(x, y, c)]; }
  float At(int x, int y, int c = 0) const { return data[Index(x, y, c)]; }
  float* Plane(int c) { return data.data() + static_cast<size_t>(c) * width * height; }
  const float* Plane(int c) const { return data.data() + static_cast<size_t>(c) * width * height; }
};

}  // namespace sdmvs
