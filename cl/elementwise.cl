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

/* out = log(1 + exp(x)) = max(x, 0) + log1p(exp(-|x|)), without overflow. */
__kernel void crbm_softplus(__global const float* x, ulong x_off, __global float* out,
                            ulong out_off, ulong n) {
  const ulong i = get_global_id(0);
  if (i >= n) return;
  const float v = x[x_off + i];
  out[out_off + i] = fmax(v, 0.0f) + log1p(exp(-fabs(v)));
}

/* increment = momentum * increment + rate * (gradient - decay * value); value += increment. */
__kernel void crbm_momentum_update(__global float* w, ulong w_off, __global const float* g,
                                   ulong g_off, __global float* inc, ulong inc_off, ulong n,
                                   float rate, float momentum, float decay) {
  const ulong i = get_global_id(0);
  if (i >= n) return;
  const float step = momentum * inc[inc_off + i] + rate * (g[g_off + i] - decay * w[w_off + i]);
  inc[inc_off + i] = step;
  w[w_off + i] += step;
}

/* out(i, :) = [past(i, d:), frame(i, :)] over rows of `width` = past.cols(). */
__kernel void crbm_shift_history(__global const float* past, ulong past_off,
                                 __global const float* frame, ulong frame_off, __global float* out,
                                 ulong out_off, ulong n, ulong width, ulong d) {
  const ulong e = get_global_id(0);
  if (e >= n) return;
  const ulong i = e / width, c = e - i * width;
  out[out_off + e] = c + d < width ? past[past_off + e + d] : frame[frame_off + i * d + (c + d - width)];
}

// out = a^T, a rows x cols (out(j, i) = a(i, j)): one work-item per 4 x 4 block, so that each
// reads four runs of a row of a and writes four runs of a row of out; blocks = ceil(rows / 4) *
// ceil(cols / 4), consecutive items along a row of a.
__kernel void crbm_transpose(__global const float* a, ulong a_off, __global float* out, ulong out_off,
                             ulong blocks, ulong rows, ulong cols) {
  const ulong e = get_global_id(0);
  if (e >= blocks) return;
  const ulong col_blocks = (cols + 3) / 4;
  const ulong i0 = (e / col_blocks) * 4, j0 = (e - (e / col_blocks) * col_blocks) * 4;
  const ulong ni = min((ulong)4, rows - i0), nj = min((ulong)4, cols - j0);
  float t[4][4];
  for (ulong r = 0; r < ni; ++r)
    for (ulong c = 0; c < nj; ++c) t[r][c] = a[a_off + (i0 + r) * cols + j0 + c];
  for (ulong c = 0; c < nj; ++c)
    for (ulong r = 0; r < ni; ++r) out[out_off + (j0 + c) * rows + i0 + r] = t[r][c];
}

// out(r, i * m + k) = a(r, i) * b(r, k): row-wise outer products (three-way interactions).
__kernel void crbm_row_outer(__global const float* a, ulong a_off, __global const float* b, ulong b_off,
                             __global float* out, ulong out_off, ulong total, ulong n, ulong m) {
  const ulong e = get_global_id(0);
  if (e >= total) return;
  const ulong r = e / (n * m), c = e - r * n * m, i = c / m, k = c - i * m;
  out[out_off + e] = a[a_off + r * n + i] * b[b_off + r * m + k];
}

// out(r, i) = sum_k t(r, i * m + k) * b(r, k), summed in k order (as the CPU backend does).
__kernel void crbm_row_contract(__global const float* t, ulong t_off, __global const float* b, ulong b_off,
                                __global float* out, ulong out_off, ulong total, ulong n, ulong m) {
  const ulong e = get_global_id(0);
  if (e >= total) return;
  const ulong r = e / n;
  __global const float* tr = t + t_off + e * m;
  __global const float* br = b + b_off + r * m;
  float acc = 0.0f;
  for (ulong k = 0; k < m; ++k) acc += tr[k] * br[k];
  out[out_off + e] = acc;
}
