// filter.cl — checkerboard median filter and map export (DESIGN §3.10).
//
// What it computes: CheckerboardMedianFilter replaces the depth of each pixel of one colour
// (whose cost is >= min_cost) by the median of its own depth and the depths of up to 20
// neighbours (axis offsets 1, 3, 5 and the 8 knight moves, all of the other colour), keeping
// its normal. ExportMaps writes depth (camera z), normal (3 planes) and cost.
//
// Defines: none.

#define FILTER_MAX_VALUES 21

__constant int kFilterOffsets[FILTER_MAX_VALUES - 1][2] = {
    {-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-3, 0}, {3, 0}, {0, -3}, {0, 3}, {-5, 0}, {5, 0},
    {0, -5}, {0, 5}, {-1, -2}, {1, -2}, {-1, 2}, {1, 2}, {-2, -1}, {2, -1}, {-2, 1}, {2, 1}};

__kernel void CheckerboardMedianFilter(int width, int height, float4 K, __global float4* planes,
                                       __global const float* costs, float min_cost, int color) {
  const int y = get_global_id(1);
  const int x = 2 * get_global_id(0) + ((y & 1) ^ color);
  if (y >= height || x >= width) return;
  const int center = y * width + x;
  if (costs[center] < min_cost) return;
  const float4 plane = planes[center];
  const float u = (float)x + 0.5f, v = (float)y + 0.5f;
  float values[FILTER_MAX_VALUES];
  int n = 0;
  values[n++] = DepthFromPlane(K, plane, u, v);
  for (int k = 0; k < FILTER_MAX_VALUES - 1; ++k) {
    const int xx = x + kFilterOffsets[k][0], yy = y + kFilterOffsets[k][1];
    if (xx < 0 || xx >= width || yy < 0 || yy >= height) continue;
    values[n++] = DepthFromPlane(K, planes[yy * width + xx], (float)xx + 0.5f, (float)yy + 0.5f);
  }
  for (int i = 1; i < n; ++i) {  // insertion sort: n <= 21
    const float value = values[i];
    int j = i;
    while (j > 0 && values[j - 1] > value) {
      values[j] = values[j - 1];
      --j;
    }
    values[j] = value;
  }
  const float median = (n & 1) ? values[n / 2] : 0.5f * (values[n / 2 - 1] + values[n / 2]);
  const float3 normal = (float3)(plane.x, plane.y, plane.z);
  planes[center] = (float4)(plane.x, plane.y, plane.z, PlaneDistance(K, normal, u, v, median));
}

__kernel void ExportMaps(int width, int height, float4 K, __global const float4* planes,
                         __global const float* costs, __global float* depth_out,
                         __global float* normal_out, __global float* cost_out) {
  const int x = get_global_id(0), y = get_global_id(1);
  if (x >= width || y >= height) return;
  const int center = y * width + x;
  const int num_pixels = width * height;
  const float4 plane = planes[center];
  depth_out[center] = DepthFromPlane(K, plane, (float)x + 0.5f, (float)y + 0.5f);
  normal_out[center] = plane.x;
  normal_out[num_pixels + center] = plane.y;
  normal_out[2 * num_pixels + center] = plane.z;
  cost_out[center] = costs[center];
}
