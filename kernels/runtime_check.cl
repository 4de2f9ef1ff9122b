// runtime_check.cl: two tiny kernels that prove a device builds -D specialised programs, runs
// them and synchronises work-groups correctly (tests/cl and `sdmvs devices --check`).
//   saxpy:     y[i] = SAXPY_A * x[i] + y[i] for i < n.
//   block_sum: sums[g] = x[g * BLOCK_SIZE] + ... + x[g * BLOCK_SIZE + BLOCK_SIZE - 1], elements
//              at or past n counting as 0; one work-group of BLOCK_SIZE work-items per block,
//              a tree reduction in __local memory with barrier() (OpenCL C 1.2 has no
//              work_group_reduce). The global size is a multiple of the local size because
//              PoCL has no non-uniform work-groups; work-items past n still join the barriers.
// Both constants must be given as build options, e.g. "-DSAXPY_A=2.5f -DBLOCK_SIZE=64", so a
// missing define is a build error rather than a silent default.
#ifndef SAXPY_A
#error "runtime_check.cl needs -DSAXPY_A=<float>"
#endif
#ifndef BLOCK_SIZE
#error "runtime_check.cl needs -DBLOCK_SIZE=<power of two>"
#endif
#if (BLOCK_SIZE & (BLOCK_SIZE - 1)) != 0
#error "BLOCK_SIZE must be a power of two"
#endif

__kernel void saxpy(__global const float* x, __global float* y, const uint n) {
  const uint i = get_global_id(0);
  if (i < n) y[i] = SAXPY_A * x[i] + y[i];
}

__kernel __attribute__((reqd_work_group_size(BLOCK_SIZE, 1, 1)))
void block_sum(__global const float* x, __global float* sums, const uint n) {
  __local float partial[BLOCK_SIZE];
  const uint lid = get_local_id(0);
  const uint i = get_global_id(0);
  partial[lid] = i < n ? x[i] : 0.0f;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (uint stride = BLOCK_SIZE / 2; stride > 0; stride /= 2) {
    if (lid < stride) partial[lid] += partial[lid + stride];
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  if (lid == 0) sums[get_group_id(0)] = partial[0];
}
