/* One Gibbs half-sweep through binary hiddens (Backend::gibbs_hidden), one work-group per row:
 *   prob = sigma(bias + xg op(W)),  sample = (u < prob),  out = (sample op(W)^T) .* gate + out_bias,
 * xg = x .* gate. hidden_major: W is H x F (a factored model's Wh, op(W) = W^T); else W is F x H.
 * The row's x, xg and hidden inputs / samples live in local memory, so one launch replaces the
 * GEMM, sampling and GEMM of the unfused path, for all `steps` steps of a chain (each step's
 * output is the next one's x; step s reads the draw step_blocks * s blocks on). Element (r, j)
 * uses Philox block (r H + j) / 4, lane (r H + j) % 4, as crbm_bias_sigmoid_bernoulli does.
 * out may alias x: a group reads its row before it writes it.
 *
 * Both products are written as float8 arithmetic inside a work-item, along W's rows: a CPU
 * device (PoCL) then runs vector code, where lanes F apart would leave it scalar and strided. */
#pragma OPENCL FP_CONTRACT OFF
#ifndef CRBM_PHILOX_H
#include "philox.h"
#endif

/* sum_i w[i] v[i] over one contiguous row of W, in two float8 chains (twice the FMAs in flight). */
float crbm_row_dot(__global const float* w, __local const float* v, uint n) {
  float8 acc8 = (float8)(0.0f), bcc8 = (float8)(0.0f);
  uint i = 0;
  for (; i + 16 <= n; i += 16) {
    acc8 = fma(vload8(0, w + i), vload8(0, v + i), acc8);
    bcc8 = fma(vload8(0, w + i + 8), vload8(0, v + i + 8), bcc8);
  }
  for (; i + 8 <= n; i += 8) acc8 = fma(vload8(0, w + i), vload8(0, v + i), acc8);
  float acc = crbm_sum8(acc8 + bcc8);  /* crbm_sum8: cl/gemm.cl, earlier in the program */
  for (; i < n; ++i) acc = fma(w[i], v[i], acc);
  return acc;
}

/* out[c] = sum_i v[i] w[i * stride + c] for the columns c0 .. c0 + 7 (those below cols) of a
 * row-major W, written to out[c - c0]. */
void crbm_columns8(__global const float* w, uint stride, uint c0, uint cols,
                   __local const float* v, uint n, float* out) {
  if (c0 + 8 <= cols) {
    float8 acc = (float8)(0.0f), bcc = (float8)(0.0f);  /* two chains: even and odd i */
    uint i = 0;
    for (; i + 2 <= n; i += 2) {
      acc = fma((float8)(v[i]), vload8(0, w + (ulong)i * stride + c0), acc);
      bcc = fma((float8)(v[i + 1]), vload8(0, w + (ulong)(i + 1) * stride + c0), bcc);
    }
    if (i < n) acc = fma((float8)(v[i]), vload8(0, w + (ulong)i * stride + c0), acc);
    vstore8(acc + bcc, 0, out);
    return;
  }
  for (uint c = c0; c < cols; ++c) {
    float acc = 0.0f;
    for (uint i = 0; i < n; ++i) acc = fma(v[i], w[(ulong)i * stride + c], acc);
    out[c - c0] = acc;
  }
}

__kernel void crbm_gibbs_hidden(__global const float* x, ulong x_off, __global const float* gate,
                                ulong gate_off, int has_gate, __global const float* w, ulong w_off,
                                int hidden_major, __global const float* bias, ulong bias_off,
                                __global float* prob, ulong prob_off, __global float* sample,
                                ulong sample_off, __global float* out, ulong out_off,
                                __global const float* out_bias, ulong out_bias_off, int has_out_bias,
                                ulong f_dim, ulong h_dim, ulong seed, ulong stream, ulong offset,
                                ulong step_blocks, int steps, __local float* xv, __local float* xg,
                                __local float* s) {
  const ulong r = get_group_id(0);
  const uint lid = (uint)get_local_id(0), lsize = (uint)get_local_size(0);
  const uint f_n = (uint)f_dim, h_n = (uint)h_dim;
  __global const float* xr = x + x_off + r * f_dim;
  __global const float* gr = gate + gate_off + r * f_dim;
  __global const float* obr = out_bias + out_bias_off + r * f_dim;
  __global const float* wm = w + w_off;
  for (uint f = lid; f < f_n; f += lsize) xv[f] = xr[f];
  for (int step = 0; step < steps; ++step) {
    barrier(CLK_LOCAL_MEM_FENCE);
    for (uint f = lid; f < f_n; f += lsize) xg[f] = has_gate ? xv[f] * gr[f] : xv[f];
    barrier(CLK_LOCAL_MEM_FENCE);
    /* s = xg op(W): the hidden inputs */
    if (hidden_major) {
      for (uint j = lid; j < h_n; j += lsize) s[j] = crbm_row_dot(wm + (ulong)j * f_dim, xg, f_n);
    } else {
      for (uint c0 = 8 * lid; c0 < h_n; c0 += 8 * lsize) {
        float part[8];
        crbm_columns8(wm, h_n, c0, h_n, xg, f_n, part);
        for (uint c = c0; c < min(c0 + 8, h_n); ++c) s[c] = part[c - c0];
      }
    }
    barrier(CLK_LOCAL_MEM_FENCE);
    /* One Philox block per work-item: the row's elements e = r H + j lie in blocks e0/4 ..
     * (e0 + H - 1)/4, the first and last shared with the neighbouring rows. */
    const ulong step_offset = offset + (ulong)step * step_blocks;
    const ulong e0 = r * h_dim, first = e0 / 4, last = (e0 + h_dim - 1) / 4;
    for (ulong kb = first + lid; kb <= last; kb += lsize) {
      const crbm_philox_block blk = crbm_philox_block_at(seed, stream, step_offset + kb);
      for (uint lane = 0; lane < 4; ++lane) {
        const ulong e = 4 * kb + lane;
        if (e < e0 || e >= e0 + h_dim) continue;
        const uint j = (uint)(e - e0);
        const float p = 1.0f / (1.0f + exp(-(bias[bias_off + e] + s[j])));
        const float smp = crbm_uniform_from_bits(blk.x[lane]) < p ? 1.0f : 0.0f;
        prob[prob_off + e] = p;
        sample[sample_off + e] = smp;
        s[j] = smp;
      }
    }
    barrier(CLK_LOCAL_MEM_FENCE);
    /* xv = (s op(W)^T) .* gate + out_bias: the next step's input, or the result */
    if (hidden_major) {
      for (uint c0 = 8 * lid; c0 < f_n; c0 += 8 * lsize) {
        float part[8];
        crbm_columns8(wm, f_n, c0, f_n, s, h_n, part);
        for (uint c = c0; c < min(c0 + 8, f_n); ++c) {
          const float g = has_gate ? part[c - c0] * gr[c] : part[c - c0];
          xv[c] = has_out_bias ? g + obr[c] : g;
        }
      }
    } else {
      for (uint f = lid; f < f_n; f += lsize) {
        const float acc = crbm_row_dot(wm + (ulong)f * h_dim, s, h_n);
        const float g = has_gate ? acc * gr[f] : acc;
        xv[f] = has_out_bias ? g + obr[f] : g;
      }
    }
  }
  barrier(CLK_LOCAL_MEM_FENCE);
  __global float* outr = out + out_off + r * f_dim;
  for (uint f = lid; f < f_n; f += lsize) outr[f] = xv[f];
}
