// test_blocks.cl — thin kernels that expose each PatchMatch building block to the tests in
// tests/kernels/kernel_blocks_test.cpp, which compare them with the C++ twins in
// src/mvs/reference/. Not part of the library; built together with the PatchMatch files.
//
// Defines: those of the PatchMatch program (NUM_SOURCES, NUM_VIEW_SAMPLES, WINDOW_RADIUS,
//          WINDOW_STEP, SIGMA_SPATIAL, SIGMA_COLOR).

__kernel void TestPhilox(__global const uint4* counters, uint2 key, __global uint4* out) {
  const int i = get_global_id(0);
  out[i] = Philox4x32(counters[i], key);
}

__kernel void TestStream(uint seed_lo, uint seed_hi, uint view, uint iteration, uint purpose,
                         int draws, __global float* out) {
  const int i = get_global_id(0);
  RandomStream s = MakeStream(seed_lo, seed_hi, view, (uint)i, iteration, purpose);
  for (int k = 0; k < draws; ++k) out[i * draws + k] = NextUniform(&s);
}

// PortableExp8 on the 8 values of item i (BuildRefPatch's weights), and PortableExp on each.
__kernel void TestExp(__global const float* x, __global float* out8, __global float* out1) {
  const int i = get_global_id(0);
  vstore8(PortableExp8(vload8(i, x)), i, out8);
  for (int k = 0; k < 8; ++k) out1[8 * i + k] = PortableExp(x[8 * i + k]);
}

// Per item: h[9], ApplyHomography(h, uv) (3), DepthFromPlane (1), PlaneDistance back (1).
__kernel void TestGeometry(float4 K, __global const float* src_params,
                           __global const float4* planes, __global const float2* uv,
                           __global float* out) {
  const int i = get_global_id(0);
  float h[9];
  PlaneHomography(src_params, planes[i], h);
  const float3 q = ApplyHomography(h, uv[i].x, uv[i].y);
  const float depth = DepthFromPlane(K, planes[i], uv[i].x, uv[i].y);
  const float3 n = (float3)(planes[i].x, planes[i].y, planes[i].z);
  __global float* o = out + i * 14;
  for (int k = 0; k < 9; ++k) o[k] = h[k];
  o[9] = q.x; o[10] = q.y; o[11] = q.z;
  o[12] = depth;
  o[13] = PlaneDistance(K, n, uv[i].x, uv[i].y, depth);
}

__kernel void TestBilinear(__global const float* image, int width, int height,
                           __global const float2* uv, __global float* out) {
  const int i = get_global_id(0);
  out[i] = SampleBilinear(image, width, height, uv[i].x, uv[i].y);
}

// C_pc's Laplacian: bilinear at uv[i], and at the pixel (int) uv[i] itself.
__kernel void TestLaplacian(__global const float* image, int width, int height,
                            __global const float2* uv, __global float* out) {
  const int i = get_global_id(0);
  out[2 * i] = SampleLaplacianBilinear(image, width, height, uv[i].x, uv[i].y);
  const int x = clamp((int)uv[i].x, 0, width - 1), y = clamp((int)uv[i].y, 0, height - 1);
  out[2 * i + 1] = LaplacianAt(image, width, height, x, y);
}

// Cost of planes[i] at pixels[i] against source 0 (photometric) and its geometric term.
__kernel void TestCosts(__global const float* images, float4 K, __global const float* src_params,
                        __global const int* view_info, __global const uchar4* boundaries,
                        __global const float* src_depths, float geom_max_cost,
                        __global const int2* pixels, __global const float4* planes,
                        __global float* out) {
  const int i = get_global_id(0);
  RefPatch patch;
  BuildRefPatch(images, view_info, boundaries, pixels[i].x, pixels[i].y, &patch);
  out[2 * i] = SourceCost(&patch, pixels[i].x, pixels[i].y, planes[i], src_params, view_info,
                          images, 0, 0);
  __global const int* si = view_info + VIEW_INFO_STRIDE;
  out[2 * i + 1] = GeometricCost(K, pixels[i].x, pixels[i].y, planes[i], src_params,
                                 src_depths + si[VIEW_INFO_EXTRA], si[0], si[1], geom_max_cost);
}

// View weights of item i from costs[i * 8 * NUM_SOURCES ...] and prior[i * NUM_SOURCES ...].
__kernel void TestViewWeights(__global const float* costs, __global const float* priors,
                              int iteration, uint seed_lo, uint seed_hi, __global float* out) {
  const int i = get_global_id(0);
  float c[NUM_CANDIDATES * NUM_SOURCES];
  float p[NUM_SOURCES];
  float w[NUM_SOURCES];
  for (int k = 0; k < NUM_CANDIDATES * NUM_SOURCES; ++k) c[k] = costs[i * NUM_CANDIDATES * NUM_SOURCES + k];
  for (int k = 0; k < NUM_SOURCES; ++k) p[k] = priors[i * NUM_SOURCES + k];
  RandomStream s = MakeStream(seed_lo, seed_hi, 0u, (uint)i, (uint)iteration, 1u);
  const float sum = ViewWeights(c, p, iteration, &s, w);
  for (int k = 0; k < NUM_SOURCES; ++k) out[i * (NUM_SOURCES + 1) + k] = w[k];
  out[i * (NUM_SOURCES + 1) + NUM_SOURCES] = sum;
}

// Per item: RandomNormal (3) then PerturbNormal of normals[i] (3), for the ray through uv[i].
__kernel void TestNormals(float4 K, uint seed_lo, uint seed_hi, __global const float2* uv,
                          __global const float4* normals, float max_angle, __global float* out) {
  const int i = get_global_id(0);
  RandomStream s = MakeStream(seed_lo, seed_hi, 3u, (uint)i, 7u, 2u);
  const float3 ray = PixelRay(K, uv[i].x, uv[i].y);
  const float3 a = RandomNormal(&s, ray);
  const float3 n = (float3)(normals[i].x, normals[i].y, normals[i].z);
  const float3 b = PerturbNormal(&s, n, ray, max_angle);
  __global float* o = out + 6 * i;
  o[0] = a.x; o[1] = a.y; o[2] = a.z;
  o[3] = b.x; o[4] = b.y; o[5] = b.z;
}

// problem.cl PlanarPriorCost of item i: (cost, flat) against planes[i] at uv[i] with priors[i].
__kernel void TestPlanarPriorCost(float4 K, float w_ms, __global const float* costs,
                                  __global const int* flat, __global const float2* uv,
                                  __global const float4* planes, __global const float4* priors,
                                  __global float* out) {
  const int i = get_global_id(0);
  out[i] = PlanarPriorCost(costs[i], flat[i], w_ms, K, uv[i].x, uv[i].y, planes[i], priors[i]);
}

// refine.cl's SphericalMove and NextDirections on item i: n = normals[i].xyz rotated about
// e1 = axes1[i].xyz by normals[i].w, then about e2 = axes2[i].xyz by axes1[i].w; out[3i] =
// (n'', NextDirections succeeded), out[3i + 1] = e1', out[3i + 2] = e2'.
__kernel void TestSphericalMove(__global const float4* normals, __global const float4* axes1,
                                __global const float4* axes2, __global float4* out) {
  const int i = get_global_id(0);
  const float3 n = normals[i].xyz;
  const float3 n2 = SphericalMove(n, axes1[i].xyz, axes2[i].xyz, normals[i].w, axes1[i].w);
  float3 e1 = (float3)(0.0f), e2 = (float3)(0.0f);
  const bool ok = NextDirections(n, n2, &e1, &e2);
  out[3 * i] = (float4)(n2, ok ? 1.0f : 0.0f);
  out[3 * i + 1] = (float4)(e1, 0.0f);
  out[3 * i + 2] = (float4)(e2, 0.0f);
}
