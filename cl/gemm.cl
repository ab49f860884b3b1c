// C = alpha op(A) op(B) + beta C (row-major) for products with few rows: generation with one
// stream runs ~400 such products per frame (1 x 600 x 200 and the like), where a tiled GEMM's
// set-up costs far more than its arithmetic. trans_a: A is stored k x m; trans_b: B is stored
// n x k. With beta = 0, C is not read (it may hold NaN).
//
// One work-item computes eight neighbouring elements of a row of C, in float8 arithmetic along
// B's rows (op(B) = B) or as float8 dot products of contiguous rows (op(B) = B^T): a CPU device
// (PoCL) then runs vector code instead of one strided scalar chain per work-item.
#pragma OPENCL FP_CONTRACT OFF

/* The sum of a float8's lanes, pairwise (the reduction of every float8 dot product here). */
float crbm_sum8(float8 s) {
  return ((s.s0 + s.s1) + (s.s2 + s.s3)) + ((s.s4 + s.s5) + (s.s6 + s.s7));
}

float crbm_dot_rows(__global const float* a, ulong a_step, __global const float* b, ulong k) {
  float acc = 0.0f;
  ulong i = 0;
  if (a_step == 1) {
    float8 acc8 = (float8)(0.0f);
    for (; i + 8 <= k; i += 8) acc8 = fma(vload8(0, a + i), vload8(0, b + i), acc8);
    acc = crbm_sum8(acc8);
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

// Tiled GEMM for CPU devices (PoCL), where CLBlast reaches a fraction of the host's GEMM rate:
// each work-item computes a tile of C in float8 registers, and a work-group's consecutive
// work-items walk down the rows of C, so they share the same panel of B in cache.
//
// crbm_gemm_rows: op(B) = B (B stored k x n). Tile: 4 rows x 32 columns (four float8 pieces per
// row); per k step four float8 pieces of a row of B and four values of op(A) (A stored m x k,
// or k x m with trans_a): 16 multiply-adds for 8 loads. Tiles at the right and bottom edges are
// shifted inside C (n >= 32 is required) and store only their own elements, so every load
// stays in bounds and there is no scalar edge code.
#define CRBM_TILE_M 4
#define CRBM_TILE_N 32

__kernel void crbm_gemm_rows(__global const float* a, ulong a_off, __global const float* b, ulong b_off,
                             __global float* c, ulong c_off, uint m, uint n, uint k, int trans_a,
                             float alpha, float beta) {
  const uint row_tiles = (m + CRBM_TILE_M - 1) / CRBM_TILE_M;
  const uint col_tiles = (n + CRBM_TILE_N - 1) / CRBM_TILE_N;
  const uint t = (uint)get_global_id(0);
  if (t >= row_tiles * col_tiles) return;
  const uint tr = t % row_tiles, tc = t / row_tiles;
  const uint c0 = min(tc * CRBM_TILE_N, n - CRBM_TILE_N);  // the tile shifted inside C
  const uint own_c = tc * CRBM_TILE_N;                     // its first own column
  const uint r0 = tr * CRBM_TILE_M;
  const uint i0 = min(r0, m - 1), i1 = min(r0 + 1, m - 1), i2 = min(r0 + 2, m - 1), i3 = min(r0 + 3, m - 1);
  __global const float* bp = b + b_off + c0;
  // op(A)(i, p) = a[a_off + i * row_step + p * col_step]
  const ulong row_step = trans_a ? 1 : k, col_step = trans_a ? m : 1;
  __global const float* a0 = a + a_off + i0 * row_step;
  __global const float* a1 = a + a_off + i1 * row_step;
  __global const float* a2 = a + a_off + i2 * row_step;
  __global const float* a3 = a + a_off + i3 * row_step;
  float8 c00 = 0, c01 = 0, c02 = 0, c03 = 0, c10 = 0, c11 = 0, c12 = 0, c13 = 0;
  float8 c20 = 0, c21 = 0, c22 = 0, c23 = 0, c30 = 0, c31 = 0, c32 = 0, c33 = 0;
  for (uint p = 0; p < k; ++p) {
    __global const float* brow = bp + (ulong)p * n;
    const float8 b0 = vload8(0, brow), b1 = vload8(1, brow), b2 = vload8(2, brow), b3 = vload8(3, brow);
    const ulong q = p * col_step;
    const float8 x0 = (float8)(a0[q]), x1 = (float8)(a1[q]), x2 = (float8)(a2[q]), x3 = (float8)(a3[q]);
    c00 = fma(x0, b0, c00); c01 = fma(x0, b1, c01); c02 = fma(x0, b2, c02); c03 = fma(x0, b3, c03);
    c10 = fma(x1, b0, c10); c11 = fma(x1, b1, c11); c12 = fma(x1, b2, c12); c13 = fma(x1, b3, c13);
    c20 = fma(x2, b0, c20); c21 = fma(x2, b1, c21); c22 = fma(x2, b2, c22); c23 = fma(x2, b3, c23);
    c30 = fma(x3, b0, c30); c31 = fma(x3, b1, c31); c32 = fma(x3, b2, c32); c33 = fma(x3, b3, c33);
  }
  float part[CRBM_TILE_M][CRBM_TILE_N];
  vstore8(c00, 0, part[0]); vstore8(c01, 1, part[0]); vstore8(c02, 2, part[0]); vstore8(c03, 3, part[0]);
  vstore8(c10, 0, part[1]); vstore8(c11, 1, part[1]); vstore8(c12, 2, part[1]); vstore8(c13, 3, part[1]);
  vstore8(c20, 0, part[2]); vstore8(c21, 1, part[2]); vstore8(c22, 2, part[2]); vstore8(c23, 3, part[2]);
  vstore8(c30, 0, part[3]); vstore8(c31, 1, part[3]); vstore8(c32, 2, part[3]); vstore8(c33, 3, part[3]);
  for (uint i = 0; i < CRBM_TILE_M && r0 + i < m; ++i) {
    __global float* cr = c + c_off + (ulong)(r0 + i) * n + c0;
    for (uint j = own_c - c0; j < CRBM_TILE_N; ++j) {
      cr[j] = beta == 0.0f ? alpha * part[i][j] : alpha * part[i][j] + beta * cr[j];
    }
  }
}

// crbm_gemm_dots: op(B) = B^T (B stored n x k) and op(A) = A (m x k): C(i, j) is the dot product
// of two contiguous rows. Tile: 4 x 4 elements in float8 pieces along k (16 multiply-adds for 8
// loads; named registers, which PoCL keeps in vector registers where arrays would spill), the
// k % 8 rest scalar. Edge tiles clamp their row indices and store only their own elements.
__kernel void crbm_gemm_dots(__global const float* a, ulong a_off, __global const float* b, ulong b_off,
                             __global float* c, ulong c_off, uint m, uint n, uint k, float alpha,
                             float beta) {
  const uint row_tiles = (m + 3) / 4, col_tiles = (n + 3) / 4;
  const uint t = (uint)get_global_id(0);
  if (t >= row_tiles * col_tiles) return;
  const uint tr = t % row_tiles, tc = t / row_tiles;
  const uint r0 = tr * 4, j0 = tc * 4;
  __global const float* a0 = a + a_off + (ulong)min(r0, m - 1) * k;
  __global const float* a1 = a + a_off + (ulong)min(r0 + 1, m - 1) * k;
  __global const float* a2 = a + a_off + (ulong)min(r0 + 2, m - 1) * k;
  __global const float* a3 = a + a_off + (ulong)min(r0 + 3, m - 1) * k;
  __global const float* b0 = b + b_off + (ulong)min(j0, n - 1) * k;
  __global const float* b1 = b + b_off + (ulong)min(j0 + 1, n - 1) * k;
  __global const float* b2 = b + b_off + (ulong)min(j0 + 2, n - 1) * k;
  __global const float* b3 = b + b_off + (ulong)min(j0 + 3, n - 1) * k;
  float8 c00 = 0, c01 = 0, c02 = 0, c03 = 0, c10 = 0, c11 = 0, c12 = 0, c13 = 0;
  float8 c20 = 0, c21 = 0, c22 = 0, c23 = 0, c30 = 0, c31 = 0, c32 = 0, c33 = 0;
  uint p = 0;
  for (; p + 8 <= k; p += 8) {
    const float8 x0 = vload8(0, a0 + p), x1 = vload8(0, a1 + p), x2 = vload8(0, a2 + p), x3 = vload8(0, a3 + p);
    const float8 y0 = vload8(0, b0 + p), y1 = vload8(0, b1 + p), y2 = vload8(0, b2 + p), y3 = vload8(0, b3 + p);
    c00 = fma(x0, y0, c00); c01 = fma(x0, y1, c01); c02 = fma(x0, y2, c02); c03 = fma(x0, y3, c03);
    c10 = fma(x1, y0, c10); c11 = fma(x1, y1, c11); c12 = fma(x1, y2, c12); c13 = fma(x1, y3, c13);
    c20 = fma(x2, y0, c20); c21 = fma(x2, y1, c21); c22 = fma(x2, y2, c22); c23 = fma(x2, y3, c23);
    c30 = fma(x3, y0, c30); c31 = fma(x3, y1, c31); c32 = fma(x3, y2, c32); c33 = fma(x3, y3, c33);
  }
  float sums[4][4] = {{crbm_sum8(c00), crbm_sum8(c01), crbm_sum8(c02), crbm_sum8(c03)},
                      {crbm_sum8(c10), crbm_sum8(c11), crbm_sum8(c12), crbm_sum8(c13)},
                      {crbm_sum8(c20), crbm_sum8(c21), crbm_sum8(c22), crbm_sum8(c23)},
                      {crbm_sum8(c30), crbm_sum8(c31), crbm_sum8(c32), crbm_sum8(c33)}};
  __global const float* ar[4] = {a0, a1, a2, a3};
  __global const float* br[4] = {b0, b1, b2, b3};
  for (uint i = 0; i < 4 && r0 + i < m; ++i) {
    for (uint j = 0; j < 4 && j0 + j < n; ++j) {
      float sum = sums[i][j];
      for (uint q = p; q < k; ++q) sum = fma(ar[i][q], br[j][q], sum);
      __global float* ce = c + c_off + (ulong)(r0 + i) * n + j0 + j;
      *ce = beta == 0.0f ? alpha * sum : alpha * sum + beta * *ce;
    }
  }
}
