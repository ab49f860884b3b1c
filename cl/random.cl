/* Random draws from Philox4x32-10 (philox.h): one work-item per Philox block, i.e. per four
 * consecutive elements, so the result does not depend on the work-group size. */
#pragma OPENCL FP_CONTRACT OFF
#ifndef CRBM_PHILOX_H
#include "philox.h"
#endif

__kernel void crbm_uniform(__global float* out, ulong out_off, ulong n, ulong seed, ulong stream,
                           ulong offset) {
  const ulong b = get_global_id(0);
  if (4 * b >= n) return;
  const crbm_philox_block blk = crbm_philox_block_at(seed, stream, offset + b);
  for (int lane = 0; lane < 4 && 4 * b + lane < n; ++lane) {
    out[out_off + 4 * b + lane] = crbm_uniform_from_bits(blk.x[lane]);
  }
}

__kernel void crbm_bernoulli(__global const float* prob, ulong prob_off, __global float* out,
                             ulong out_off, ulong n, ulong seed, ulong stream, ulong offset) {
  const ulong b = get_global_id(0);
  if (4 * b >= n) return;
  const crbm_philox_block blk = crbm_philox_block_at(seed, stream, offset + b);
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
  for (int lane = 0; lane < 4 && 4 * b + lane < n; ++lane) {
    const ulong j = 4 * b + lane;
    const float v = has_bias ? x[x_off + j] + bias[bias_off + j % cols] : x[x_off + j];
    const float p = 1.0f / (1.0f + exp(-v));
    prob[prob_off + j] = p;
    sample[sample_off + j] = crbm_uniform_from_bits(blk.x[lane]) < p ? 1.0f : 0.0f;
  }
}
