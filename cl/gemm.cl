// C = alpha op(A) op(B) + beta C (row-major) for products with few rows: generation with one
// stream runs ~400 such products per frame (1 x 600 x 200 and the like), where a tiled GEMM's
// set-up costs far more than its arithmetic. trans_a: A is stored k x m; trans_b: B is stored
// n x k. With beta = 0, C is not read (it may hold NaN).
//
// One work-item computes eight neighbouring elements of a row of C, in float8 arithmetic along
// B's rows (op(B) = B) or as float8 dot products of contiguous rows (op(B) = B^T): a CPU device
// (PoCL) then runs vector code instead of one strided scalar chain per work-item.
#pragma OPENCL FP_CONTRACT OFF

float crbm_dot_rows(__global const float* a, ulong a_step, __global const float* b, ulong k) {
  float acc = 0.0f;
  ulong i = 0;
  if (a_step == 1) {
    float8 acc8 = (float8)(0.0f);
    for (; i + 8 <= k; i += 8) acc8 = fma(vload8(0, a + i), vload8(0, b + i), acc8);
    acc = ((acc8.s0 + acc8.s1) + (acc8.s2 + acc8.s3)) + ((acc8.s4 + acc8.s5) + (acc8.s6 + acc8.s7));
  }
  for (; i < k; ++i) acc = fma(a[i * a_step], b[i], acc);
  return acc;
}

__kernel void crbm_gemm_small(__global const float* a, ulong a_off, __global const float* b, ulong b_off,
                              __global float* c, ulong c_off, ulong m, ulong n, ulong k, int trans_a,
                              int trans_b, float alpha, float beta) {
  const ulong chunks = (n + 7) / 8;
  const ulong e = get_global_id(0);
  if (e >= m * chunks) return;
  const ulong r = e / chunks, j0 = (e - r * chunks) * 8;
  __global const float* ap = a + a_off + (trans_a ? r : r * k);
  const ulong a_step = trans_a ? m : 1;
  float part[8];
  if (!trans_b && j0 + 8 <= n) {
    __global const float* bp = b + b_off + j0;
    float8 acc = (float8)(0.0f);
    for (ulong i = 0; i < k; ++i) acc = fma((float8)(ap[i * a_step]), vload8(0, bp + i * n), acc);
    vstore8(acc, 0, part);
  } else {
    for (ulong j = j0; j < min(j0 + 8, n); ++j) {
      if (trans_b) {
        part[j - j0] = crbm_dot_rows(ap, a_step, b + b_off + j * k, k);
      } else {
        float acc = 0.0f;
        for (ulong i = 0; i < k; ++i) acc = fma(ap[i * a_step], b[b_off + i * n + j], acc);
        part[j - j0] = acc;
      }
    }
  }
  __global float* cr = c + c_off + r * n;
  for (ulong j = j0; j < min(j0 + 8, n); ++j) {
    cr[j] = beta == 0.0f ? alpha * part[j - j0] : alpha * part[j - j0] + beta * cr[j];
  }
}
