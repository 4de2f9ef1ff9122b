// terms.cl — the three cost terms of each pixel's current hypothesis, for the EM M-step
// (DESIGN §3.8): per pixel the mean over its selected sources (all sources when none is
// selected) of C_ms, C_rp (geometric passes; 0 otherwise) and C_pc, each unweighted.
//
// Defines: those of the PatchMatch program.

__kernel void ExportCostTerms(PROBLEM_ARGS, __global const float4* planes,
                              __global const uint* selected, __global float* terms) {
  MAKE_PROBLEM(pb);
  const int x = get_global_id(0), y = get_global_id(1);
  if (x >= width || y >= height) return;
  const int center = y * width + x;
  const int num_pixels = width * height;
  RefPatch patch;
  BuildRefPatch(images, view_info, boundaries, x, y, &patch);
  const float4 plane = planes[center];
  const uint bits = selected[center];
  const float depth = PlaneDepthForTerms(&pb, x, y, plane);
  const float3 m = PlaneReferenceTerm(src_params, plane);
  float ms = 0.0f, rp = 0.0f, pc = 0.0f;
  int n = 0;
  for (int j = 0; j < NUM_SOURCES; ++j) {
    if (bits != 0u && !((bits >> j) & 1u)) continue;
    PlaneInSource view;
    ProjectPlaneInSource(src_params + j * SRC_PARAM_STRIDE, m, x, y, &view);
    ms += SourceCost(&patch, x, y, plane, src_params, view_info, images, j, &view);
    if (geometric) rp += SourceGeometricCost(&pb, x, y, depth, j);
    pc += SourcePhotoConsistencyAt(&pb, x, y, view.centre, j);
    ++n;
  }
  const float inv = 1.0f / (float)max(n, 1);
  terms[center] = ms * inv;
  terms[num_pixels + center] = rp * inv;
  terms[2 * num_pixels + center] = pc * inv;
}
