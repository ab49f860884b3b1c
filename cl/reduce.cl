/* Reductions. Column sums: one work-item per column, rows summed in order. Sum of squares: one
 * work-group of CRBM_REDUCE_LOCAL_SIZE items (set by the host prelude), a tree in local memory. */
#pragma OPENCL FP_CONTRACT OFF

#ifndef CRBM_REDUCE_LOCAL_SIZE
#define CRBM_REDUCE_LOCAL_SIZE 256
#endif

/* out(j) = alpha * sum_i x(i, j) + beta * out(j); beta == 0 ignores out. */
__kernel void crbm_column_sums(__global const float* x, ulong x_off, ulong rows, ulong cols,
                               __global float* out, ulong out_off, float alpha, float beta) {
  const ulong j = get_global_id(0);
  if (j >= cols) return;
  float s = 0.0f;
  for (ulong i = 0; i < rows; ++i) s += x[x_off + i * cols + j];
  const float prev = beta == 0.0f ? 0.0f : beta * out[out_off + j];
  out[out_off + j] = alpha * s + prev;
}

/* out(0) = sum (a - b)^2 where has_b, else sum a^2. Launched as a single work-group. */
__kernel __attribute__((reqd_work_group_size(CRBM_REDUCE_LOCAL_SIZE, 1, 1)))
void crbm_sum_squares(__global const float* a, ulong a_off, __global const float* b, ulong b_off,
                      int has_b, ulong n, __global float* out, ulong out_off) {
  __local float partial[CRBM_REDUCE_LOCAL_SIZE];
  const uint lid = get_local_id(0);
  float s = 0.0f;
  for (ulong i = lid; i < n; i += CRBM_REDUCE_LOCAL_SIZE) {
    const float d = has_b ? a[a_off + i] - b[b_off + i] : a[a_off + i];
    s += d * d;
  }
  partial[lid] = s;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (uint stride = CRBM_REDUCE_LOCAL_SIZE / 2; stride > 0; stride >>= 1) {
    if (lid < stride) partial[lid] += partial[lid + stride];
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  if (lid == 0) out[out_off] = partial[0];
}
