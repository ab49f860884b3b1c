// C = alpha op(A) op(B) + beta C (row-major) for products with few rows, one work-item per
// element of C: generation with one stream runs ~400 such products per frame (1 x 600 x 200 and
// the like), where a tiled GEMM's set-up costs far more than its arithmetic. trans_a: A is
// stored k x m; trans_b: B is stored n x k. With beta = 0, C is not read (it may hold NaN).
__kernel void crbm_gemm_small(__global const float* a, ulong a_off, __global const float* b, ulong b_off,
                              __global float* c, ulong c_off, ulong m, ulong n, ulong k, int trans_a,
                              int trans_b, float alpha, float beta) {
  const ulong e = get_global_id(0);
  if (e >= m * n) return;
  const ulong r = e / n, j = e - r * n;
  __global const float* ap = a + a_off + (trans_a ? r : r * k);
  __global const float* bp = b + b_off + (trans_b ? j * k : j);
  const ulong a_step = trans_a ? m : 1, b_step = trans_b ? 1 : n;
  float acc = 0.0f;
  for (ulong i = 0; i < k; ++i) acc = fma(ap[i * a_step], bp[i * b_step], acc);
  c[c_off + e] = beta == 0.0f ? alpha * acc : alpha * acc + beta * c[c_off + e];
}
