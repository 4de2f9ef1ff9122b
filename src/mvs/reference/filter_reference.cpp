#include "mvs/reference/filter_reference.h"

#include <cstddef>

namespace sdmvs::reference {

namespace {

const int kFilterOffsets[kFilterMaxValues - 1][2] = {
    {-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-3, 0}, {3, 0}, {0, -3}, {0, 3}, {-5, 0}, {5, 0},
    {0, -5}, {0, 5}, {-1, -2}, {1, -2}, {-1, 2}, {1, 2}, {-2, -1}, {2, -1}, {-2, 1}, {2, 1}};

Vec4 PlaneAt(const float* planes, int index) {
  const float* p = planes + 4 * static_cast<size_t>(index);
  return {p[0], p[1], p[2], p[3]};
}

}  // namespace

void MedianFilterPixel(const Intrinsics& K, int width, int height, float* planes, const float* costs,
                       float min_cost, int x, int y) {
  const int center = y * width + x;
  if (costs[center] < min_cost) return;
  const Vec4 plane = PlaneAt(planes, center);
  const float u = static_cast<float>(x) + 0.5f, v = static_cast<float>(y) + 0.5f;
  float values[kFilterMaxValues];
  int n = 0;
  values[n++] = DepthFromPlane(K, plane, u, v);
  for (int k = 0; k < kFilterMaxValues - 1; ++k) {
    const int xx = x + kFilterOffsets[k][0], yy = y + kFilterOffsets[k][1];
    if (xx < 0 || xx >= width || yy < 0 || yy >= height) continue;
    values[n++] = DepthFromPlane(K, PlaneAt(planes, yy * width + xx), static_cast<float>(xx) + 0.5f,
                                 static_cast<float>(yy) + 0.5f);
  }
  for (int i = 1; i < n; ++i) {  // insertion sort, as the kernel (NaN depths stay where they land)
    const float value = values[i];
    int j = i;
    while (j > 0 && values[j - 1] > value) {
      values[j] = values[j - 1];
      --j;
    }
    values[j] = value;
  }
  const float median = (n & 1) ? values[n / 2] : 0.5f * (values[n / 2 - 1] + values[n / 2]);
  planes[4 * static_cast<size_t>(center) + 3] = PlaneDistance(K, Vec3{plane.x, plane.y, plane.z}, u, v, median);
}

float ExportDepth(const Intrinsics& K, const Vec4& plane, int x, int y) {
  return DepthFromPlane(K, plane, static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
}

}  // namespace sdmvs::reference
