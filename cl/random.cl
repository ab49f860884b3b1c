/* Random draws from Philox4x32-10 (philox.h): one work-item per Philox block, i.e. per four
 * consecutive elements, so the result does not depend on the work-group size. A full block takes
 * straight-line code (float4 arithmetic, each Box-Muller pair once), which a CPU device's
 * compiler vectorizes across work-items; only the last, partial block loops over its lanes. */
#pragma OPENCL FP_CONTRACT OFF
#ifndef CRBM_PHILOX_H
#include "philox.h"
#endif

/* The four uniforms of a block, as crbm_uniform_from_bits gives them (exact conversions). */
float4 crbm_uniform4(crbm_philox_block blk) {
  return convert_float4((uint4)(blk.x[0], blk.x[1], blk.x[2], blk.x[3]) >> 8) * 5.9604644775390625e-8f;
}

__kernel void crbm_uniform(__global float* out, ulong out_off, ulong n, ulong seed, ulong stream,
                           ulong offset) {
  const ulong b = get_global_id(0);
  if (4 * b >= n) return;
  const crbm_philox_block blk = crbm_philox_block_at(seed, stream, offset + b);
  if (4 * b + 4 <= n) {
    vstore4(crbm_uniform4(blk), 0, out + out_off + 4 * b);
    return;
  }
  for (int lane = 0; lane < 4 && 4 * b + lane < n; ++lane) {
    out[out_off + 4 * b + lane] = crbm_uniform_from_bits(blk.x[lane]);
  }
}

__kernel void crbm_bernoulli(__global const float* prob, ulong prob_off, __global float* out,
                             ulong out_off, ulong n, ulong seed, ulong stream, ulong offset) {
  const ulong b = get_global_id(0);
  if (4 * b >= n) return;
  const crbm_philox_block blk = crbm_philox_block_at(seed, stream, offset + b);
  if (4 * b + 4 <= n) {
    const float4 p = vload4(0, prob + prob_off + 4 * b);
    vstore4(select((float4)(0.0f), (float4)(1.0f), isless(crbm_uniform4(blk), p)), 0, out + out_off + 4 * b);
    return;
  }
  for (int lane = 0; lane < 4 && 4 * b + lane < n; ++lane) {
    const ulong j = 4 * b + lane;
    out[out_off + j] = crbm_uniform_from_bits(blk.x[lane]) < prob[prob_off + j] ? 1.0f : 0.0f;
  }
}

/* out = mean + stddev * z, or out += stddev * z when accumulate != 0. */
__kernel void crbm_gaussian(__global float* out, ulong out_off, ulong n, float mean, float stddev,
                            int accumulate, ulong seed, ulong stream, ulong offset) {
  const ulong b = get_global_id(0);
  if (4 * b >= n) return;
  const crbm_philox_block blk = crbm_philox_block_at(seed, stream, offset + b);
  if (4 * b + 4 <= n) {
    /* Both Box-Muller pairs, once each. */
    float z0, z1, z2, z3;
    crbm_gaussian_pair(blk.x[0], blk.x[1], &z0, &z1);
    crbm_gaussian_pair(blk.x[2], blk.x[3], &z2, &z3);
    const float4 z = stddev * (float4)(z0, z1, z2, z3);
    __global float* o = out + out_off + 4 * b;
    vstore4(accumulate ? vload4(0, o) + z : mean + z, 0, o);
    return;
  }
  for (int lane = 0; lane < 4 && 4 * b + lane < n; ++lane) {
    const ulong j = out_off + 4 * b + lane;
    const float z = stddev * crbm_gaussian_from_block(blk, lane);
    out[j] = accumulate ? out[j] + z : mean + z;
  }
}

/* prob = sigma(x + bias) (or sigma(x) without bias), sample = (u < prob): the hidden layer of a
 * CD step in one pass. */
__kernel void crbm_bias_sigmoid_bernoulli(__global const float* x, ulong x_off,
                                          __global const float* bias, ulong bias_off, int has_bias,
                                          __global float* prob, ulong prob_off,
                                          __global float* sample, ulong sample_off, ulong n,
                                          ulong cols, ulong seed, ulong stream, ulong offset) {
  const ulong b = get_global_id(0);
  if (4 * b >= n) return;
  const crbm_philox_block blk = crbm_philox_block_at(seed, stream, offset + b);
  if (4 * b + 4 <= n) {
    const ulong j = 4 * b;
    float4 v = vload4(0, x + x_off + j);
    if (has_bias) {
      v += (float4)(bias[bias_off + j % cols], bias[bias_off + (j + 1) % cols],
                    bias[bias_off + (j + 2) % cols], bias[bias_off + (j + 3) % cols]);
    }
    const float4 p = 1.0f / (1.0f + exp(-v));
    vstore4(p, 0, prob + prob_off + j);
    vstore4(select((float4)(0.0f), (float4)(1.0f), isless(crbm_uniform4(blk), p)), 0, sample + sample_off + j);
    return;
  }
  for (int lane = 0; lane < 4 && 4 * b + lane < n; ++lane) {
    const ulong j = 4 * b + lane;
    const float v = has_bias ? x[x_off + j] + bias[bias_off + j % cols] : x[x_off + j];
    const float p = 1.0f / (1.0f + exp(-v));
    prob[prob_off + j] = p;
    sample[sample_off + j] = crbm_uniform_from_bits(blk.x[lane]) < p ? 1.0f : 0.0f;
  }
}
