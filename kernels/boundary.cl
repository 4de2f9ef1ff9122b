// boundary.cl — boundary distances of an instance label map (DESIGN §3.2), OpenCL C 1.2.
//
// What it computes: for every pixel p of a label map, d_l, d_r, d_u, d_d = the number of
// consecutive pixels with p's label immediately left of, right of, above and below p, not
// counting p itself, stopping at the map's border, capped at BOUNDARY_DISTANCE_CAP (255).
// Label 0 (unlabelled) is a label like any other. Result per pixel: uchar4 (x = d_l, y = d_r,
// z = d_u, w = d_d).
//
// BoundaryDistancesRows: one work-item per row, a left-to-right pass (d_l) and a right-to-left
// pass (d_r). BoundaryDistancesColumns: one work-item per column, d_u and d_d alike. Each kernel
// writes only its two components (read-modify-write of the uchar4), so the two may run in
// either order, one after the other. The global size may be rounded up to a multiple of the
// local size: work-items past the last row / column return at once.
//
// Layout: pixel (x, y) is element offset + y * pitch + x of both buffers, so one tile of an
// atlas can be processed in place (a plain map: offset 0, pitch = width).
//
// Defines: none. C++ twin: src/mvs/reference/boundary_reference.{h,cpp}.

#define BOUNDARY_DISTANCE_CAP 255u

__kernel void BoundaryDistancesRows(__global const ushort* labels, __global uchar4* distances,
                                    const int width, const int height, const int offset,
                                    const int pitch) {
  const int y = get_global_id(0);
  if (y >= height) return;
  __global const ushort* row = labels + offset + (size_t)y * pitch;
  __global uchar4* out = distances + offset + (size_t)y * pitch;

  uint run = 0;
  ushort previous = row[0];
  for (int x = 0; x < width; ++x) {
    const ushort label = row[x];
    run = (x > 0 && label == previous) ? min(run + 1u, BOUNDARY_DISTANCE_CAP) : 0u;
    previous = label;
    uchar4 d = out[x];
    d.x = (uchar)run;
    out[x] = d;
  }
  run = 0;
  previous = row[width - 1];
  for (int x = width - 1; x >= 0; --x) {
    const ushort label = row[x];
    run = (x < width - 1 && label == previous) ? min(run + 1u, BOUNDARY_DISTANCE_CAP) : 0u;
    previous = label;
    uchar4 d = out[x];
    d.y = (uchar)run;
    out[x] = d;
  }
}

__kernel void BoundaryDistancesColumns(__global const ushort* labels, __global uchar4* distances,
                                       const int width, const int height, const int offset,
                                       const int pitch) {
  const int x = get_global_id(0);
  if (x >= width) return;
  __global const ushort* column = labels + offset + x;
  __global uchar4* out = distances + offset + x;

  uint run = 0;
  ushort previous = column[0];
  for (int y = 0; y < height; ++y) {
    const size_t i = (size_t)y * pitch;
    const ushort label = column[i];
    run = (y > 0 && label == previous) ? min(run + 1u, BOUNDARY_DISTANCE_CAP) : 0u;
    previous = label;
    uchar4 d = out[i];
    d.z = (uchar)run;
    out[i] = d;
  }
  run = 0;
  previous = column[(size_t)(height - 1) * pitch];
  for (int y = height - 1; y >= 0; --y) {
    const size_t i = (size_t)y * pitch;
    const ushort label = column[i];
    run = (y < height - 1 && label == previous) ? min(run + 1u, BOUNDARY_DISTANCE_CAP) : 0u;
    previous = label;
    uchar4 d = out[i];
    d.w = (uchar)run;
    out[i] = d;
  }
}
