/* Elementwise kernels and broadcasts. Offsets and sizes are in elements; every kernel checks its
 * bounds because the host rounds global sizes up to a multiple of the work-group size. */
#pragma OPENCL FP_CONTRACT OFF

__kernel void crbm_fill(__global float* y, ulong y_off, ulong n, float value) {
  const ulong i = get_global_id(0);
  if (i < n) y[y_off + i] = value;
}

/* y = alpha * x + beta * y; alpha == 0 ignores x and beta == 0 ignores y (BLAS rules). */
__kernel void crbm_axpby(__global const float* x, ulong x_off, __global float* y, ulong y_off,
                         ulong n, float alpha, float beta) {
  const ulong i = get_global_id(0);
  if (i >= n) return;
  const float xv = alpha == 0.0f ? 0.0f : alpha * x[x_off + i];
  const float yv = beta == 0.0f ? 0.0f : beta * y[y_off + i];
  y[y_off + i] = xv + yv;
}

__kernel void crbm_hadamard(__global const float* a, ulong a_off, __global const float* b,
                            ulong b_off, __global float* out, ulong out_off, ulong n) {
  const ulong i = get_global_id(0);
  if (i < n) out[out_off + i] = a[a_off + i] * b[b_off + i];
}

/* x(i, j) += alpha * row(j) over a rows x cols matrix. */
__kernel void crbm_add_row_vector(__global float* x, ulong x_off, __global const float* row,
                                  ulong row_off, ulong n, ulong cols, float alpha) {
  const ulong i = get_global_id(0);
  if (i < n) x[x_off + i] += alpha == 1.0f ? row[row_off + i % cols] : alpha * row[row_off + i % cols];
}

/* out = sigma(x + bias) (has_bias != 0) or sigma(x). */
__kernel void crbm_sigmoid(__global const float* x, ulong x_off, __global const float* bias,
                           ulong bias_off, int has_bias, __global float* out, ulong out_off,
                           ulong n, ulong cols) {
  const ulong i = get_global_id(0);
  if (i >= n) return;
  const float v = has_bias ? x[x_off + i] + bias[bias_off + i % cols] : x[x_off + i];
  out[out_off + i] = 1.0f / (1.0f + exp(-v));
}
