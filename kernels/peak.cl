// peak.cl — the device's attainable fp32 rate (`sdmvs devices --peak`, bench/): every
// work-item runs PEAK_CHAINS independent float16 multiply-add chains for `rounds` rounds, so a
// vectorising compiler has enough independent wide operations to fill the FP pipes (PoCL
// reaches the VM's peak only with explicit wide vectors and >= 8 independent chains).
// Flops per work-item: 2 * 16 * PEAK_CHAINS * rounds. The sum is written out so that nothing
// is optimised away.
//
// Defines: PEAK_CHAINS (independent chains per work-item, 1..16).

__kernel void PeakMultiplyAdd(__global float* out, int rounds, float scale) {
  const int id = get_global_id(0);
  const float16 lane = (float16)(0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f, 8.f, 9.f, 10.f, 11.f,
                                 12.f, 13.f, 14.f, 15.f);
  float16 acc[PEAK_CHAINS];
  for (int c = 0; c < PEAK_CHAINS; ++c) acc[c] = lane * 1e-3f + (float)(id + c);
  const float16 m = (float16)(scale), a = (float16)(1e-6f);
  for (int r = 0; r < rounds; ++r) {
#pragma unroll
    for (int c = 0; c < PEAK_CHAINS; ++c) acc[c] = mad(acc[c], m, a);
  }
  float16 sum = acc[0];
  for (int c = 1; c < PEAK_CHAINS; ++c) sum += acc[c];
  const float8 s8 = sum.lo + sum.hi;
  const float4 s4 = s8.lo + s8.hi;
  out[id] = s4.x + s4.y + s4.z + s4.w;
}
