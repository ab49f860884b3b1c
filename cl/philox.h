/* Philox4x32-10 counter-based random numbers, shared by the C++ host code and the OpenCL kernels.
 *
 * Element j of a draw (seed, stream, offset) reads block Philox(key = seed,
 * counter = (offset + j / 4, stream)) at lane j % 4, whatever the work-group size, so every
 * backend gives the same bits. Uniforms are (x >> 8) * 2^-24. Gaussians use a Box-Muller
 * transform built only from +, -, *, /, sqrt and bit operations (no library log / sin / cos),
 * so the CPU and OpenCL backends agree bit for bit as long as FP contraction is off and division
 * and sqrt are correctly rounded (-cl-fp32-correctly-rounded-divide-sqrt on the device).
 *
 * This file must stay valid C++ and valid OpenCL C. */
#ifndef CRBM_PHILOX_H
#define CRBM_PHILOX_H

#ifdef __OPENCL_C_VERSION__
#pragma OPENCL FP_CONTRACT OFF
typedef uint crbm_u32;
typedef ulong crbm_u64;
#define CRBM_FN inline
/* The 64-bit product's high half rather than mul_hi(), which PoCL's CPU device builds from 16-bit
 * pieces in scalar code; compilers lower this to one widening multiply (x86: vpmuludq; GPUs:
 * mul.hi / mul.wide), the same bits. */
#define CRBM_MULHI(a, b) ((crbm_u32)(((crbm_u64)(a) * (crbm_u64)(b)) >> 32))
#define CRBM_AS_U32(f) as_uint(f)
#define CRBM_AS_F32(u) as_float(u)
#define CRBM_SQRT(x) sqrt(x)
#else
#include <cmath>
#include <cstdint>
#include <cstring>
typedef std::uint32_t crbm_u32;
typedef std::uint64_t crbm_u64;
#define CRBM_FN static inline
#define CRBM_MULHI(a, b) ((crbm_u32)(((crbm_u64)(a) * (crbm_u64)(b)) >> 32))
CRBM_FN crbm_u32 crbm_as_u32(float f) {
  crbm_u32 u;
  std::memcpy(&u, &f, 4);
  return u;
}
CRBM_FN float crbm_as_f32(crbm_u32 u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
#define CRBM_AS_U32(f) crbm_as_u32(f)
#define CRBM_AS_F32(u) crbm_as_f32(u)
#define CRBM_SQRT(x) std::sqrt(x)
#endif

/* Four 32-bit outputs of one Philox block. */
typedef struct crbm_philox_block {
  crbm_u32 x[4];
} crbm_philox_block;

/* Philox4x32 with 10 rounds (Salmon et al., SC'11; Random123's philox4x32_10). */
CRBM_FN crbm_philox_block crbm_philox4x32_10(crbm_u32 c0, crbm_u32 c1, crbm_u32 c2, crbm_u32 c3,
                                             crbm_u32 k0, crbm_u32 k1) {
  for (int round = 0; round < 10; ++round) {
    const crbm_u32 hi0 = CRBM_MULHI(0xD2511F53u, c0);
    const crbm_u32 lo0 = 0xD2511F53u * c0;
    const crbm_u32 hi1 = CRBM_MULHI(0xCD9E8D57u, c2);
    const crbm_u32 lo1 = 0xCD9E8D57u * c2;
    const crbm_u32 n0 = hi1 ^ c1 ^ k0;
    const crbm_u32 n2 = hi0 ^ c3 ^ k1;
    c0 = n0;
    c1 = lo1;
    c2 = n2;
    c3 = lo0;
    k0 += 0x9E3779B9u;
    k1 += 0xBB67AE85u;
  }
  crbm_philox_block out;
  out.x[0] = c0;
  out.x[1] = c1;
  out.x[2] = c2;
  out.x[3] = c3;
  return out;
}

/* Block `index` of stream `stream` under key `seed`. */
CRBM_FN crbm_philox_block crbm_philox_block_at(crbm_u64 seed, crbm_u64 stream, crbm_u64 index) {
  return crbm_philox4x32_10((crbm_u32)index, (crbm_u32)(index >> 32), (crbm_u32)stream,
                            (crbm_u32)(stream >> 32), (crbm_u32)seed, (crbm_u32)(seed >> 32));
}

/* Uniform in [0, 1): the top 24 bits times 2^-24 (exact in float). */
CRBM_FN float crbm_uniform_from_bits(crbm_u32 x) {
  return (float)(x >> 8) * 5.9604644775390625e-8f;
}

/* Uniform in (0, 1], for the logarithm of Box-Muller. */
CRBM_FN float crbm_uniform_open_from_bits(crbm_u32 x) {
  return (float)((x >> 8) + 1u) * 5.9604644775390625e-8f;
}

/* Natural logarithm of u in [2^-24, 1] from basic operations: u = m * 2^e with m in
 * [sqrt(1/2), sqrt(2)), log m = 2 atanh(s), s = (m - 1) / (m + 1), by its odd series. */
CRBM_FN float crbm_log_basic(float u) {
  const crbm_u32 bits = CRBM_AS_U32(u);
  int e = (int)((bits >> 23) & 0xffu) - 127;
  float m = CRBM_AS_F32((bits & 0x007fffffu) | 0x3f800000u);
  const int high = m > 1.41421356f;
  m = high ? m * 0.5f : m;
  e = e + high;
  const float s = (m - 1.0f) / (m + 1.0f);
  const float s2 = s * s;
  const float p =
      s2 *
      (0.333333333f + s2 * (0.2f + s2 * (0.142857143f + s2 * (0.111111111f + s2 * 0.0909090909f))));
  const float log_m = (s + s) + (s + s) * p;
  const float fe = (float)e;
  return fe * 0.693145752f + (fe * 1.42860677e-06f + log_m);
}

/* cos and sin of 2 pi t for t in [0, 1), by quadrant reduction and Taylor polynomials on
 * [-pi/4, pi/4], into *c and *s. */
CRBM_FN void crbm_cos_sin_turn(float t, float* c, float* s) {
  const float x = t * 4.0f;
  const int q = (int)(x + 0.5f);
  const float r = (x - (float)q) * 1.57079632679f;
  const float r2 = r * r;
  const float sn =
      r * (1.0f + r2 * (-0.166666667f +
                        r2 * (0.00833333333f + r2 * (-0.000198412698f + r2 * 2.75573192e-06f))));
  const float cs =
      1.0f +
      r2 * (-0.5f + r2 * (0.0416666667f +
                          r2 * (-0.00138888889f + r2 * (2.48015873e-05f + r2 * -2.75573192e-07f))));
  /* Quadrant 0: (cs, sn), 1: (-sn, cs), 2: (-cs, -sn), 3: (sn, -cs); as selects, so that a
   * loop over many draws vectorizes. */
  const int quadrant = q & 3;
  const float a = (quadrant & 1) ? sn : cs;
  const float b = (quadrant & 1) ? cs : sn;
  *c = (quadrant == 1 || quadrant == 2) ? -a : a;
  *s = (quadrant & 2) ? -b : b;
}

/* The Box-Muller pair of two uniforms' bits: *z0 = r cos, *z1 = r sin, r = sqrt(-2 log u1). The
 * one place the arithmetic is written, so every backend's Gaussians have the same bits. */
CRBM_FN void crbm_gaussian_pair(crbm_u32 bits1, crbm_u32 bits2, float* z0, float* z1) {
  const float radius = CRBM_SQRT(-2.0f * crbm_log_basic(crbm_uniform_open_from_bits(bits1)));
  float c;
  float s;
  crbm_cos_sin_turn(crbm_uniform_from_bits(bits2), &c, &s);
  *z0 = radius * c;
  *z1 = radius * s;
}

/* Standard normal at `lane` (0..3) of a block: lanes 0/1 are cos/sin of the pair (x0, x1),
 * lanes 2/3 of the pair (x2, x3). */
CRBM_FN float crbm_gaussian_from_block(crbm_philox_block b, int lane) {
  const int pair = lane >> 1;
  float z0;
  float z1;
  crbm_gaussian_pair(b.x[2 * pair], b.x[2 * pair + 1], &z0, &z1);
  return (lane & 1) ? z1 : z0;
}

#endif /* CRBM_PHILOX_H */
