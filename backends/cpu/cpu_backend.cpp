// CPU backend. Eigen maps do the elementwise passes and the products, each pass split by rows over
// the backend's WorkerPool when it is large enough to pay for the split; where crbm is built with
// libxsmm, its JIT kernels run on the same parts every product they can; OpenBLAS runs the
// products on request (CRBM_CPU_GEMM=openblas). See "How the CPU backend uses the cores" below.
#include "cpu/cpu_backend.hpp"

#include <cblas.h>
#ifdef CRBM_WITH_XSMM
#include <libxsmm.h>
#endif

// Eigen must not start threads of its own inside products: the WorkerPool splits them.
#define EIGEN_DONT_PARALLELIZE
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <mutex>
#include <new>

#include "cpu/worker_pool.hpp"
#include "crbm/error.hpp"
#include "crbm/impl/backend_impl.hpp"
#include "philox.h"

namespace crbm {
namespace {

using MatrixMap = Eigen::Map<Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
using ArrayMap = Eigen::Map<Eigen::ArrayXf>;

// How the CPU backend uses the cores. OpenBLAS splits a product over its own threads its own way,
// and the next elementwise pass, on the calling thread, then reads and writes the rows that sit in
// the other core's cache: on these 2-vCPU machines that doubled the cost of the elementwise work of
// a CD step (writing back a 240 KB operand that the other core had read: 25 against 2.4 us). So
// every pass here, products included, splits its rows the same way over the backend's threads:
// part p of a pass over n rows is always the same rows, on the same thread, and the rows a thread
// writes in one pass are the rows it reads in the next. (OpenMP was worse still: its workers spin
// without yielding after a region and took the cores from OpenBLAS's threads, 4x slower steps.)
//
// A pass is split when its work (elements times a cost per element) reaches kSplitWork, a
// product when it has kSplitFlops; below that the calling thread does it alone.
constexpr std::int64_t kSplitWork = std::int64_t{1} << 13;
constexpr double kSplitFlops = 1e6;
constexpr std::int64_t kMinRowsPerPart = 8;

// Runs body(begin, end) over [0, n): one contiguous chunk (a multiple of grain) per thread of the
// pool when n * cost >= kSplitWork, else all of it on the calling thread.
template <typename Body>
void parallel_range(WorkerPool& pool, std::int64_t n, std::int64_t grain, std::int64_t cost,
                    Body body) {
  const int parts = pool.threads();
  if (parts == 1 || n * cost < kSplitWork || n < 2 * grain) {
    body(std::int64_t{0}, n);
    return;
  }
  std::int64_t chunk = (n + parts - 1) / parts;
  chunk = (chunk + grain - 1) / grain * grain;
  pool.run(parts, [&](int p) {
    const std::int64_t begin = std::min(n, p * chunk);
    const std::int64_t end = std::min(n, begin + chunk);
    if (begin < end) body(begin, end);
  });
}

class HostBuffer final : public Buffer {
 public:
  HostBuffer(const Backend* owner, std::size_t bytes) : Buffer(owner, bytes) {
    const std::size_t rounded = (bytes + 63) / 64 * 64;
    data_ = static_cast<float*>(std::aligned_alloc(64, rounded));
    if (!data_) throw std::bad_alloc();
  }
  ~HostBuffer() override { std::free(data_); }
  float* data() const { return data_; }
  // Whether the last product that wrote this buffer was split over the pool's threads: the
  // parameter update follows it (see do_momentum_update).
  bool rows_split = false;

 private:
  float* data_;
};

HostBuffer& host(const Tensor& t) { return *static_cast<HostBuffer*>(t.buffer()); }

float* ptr(const Tensor& t) { return host(t).data() + t.offset(); }
std::int32_t* iptr(const Tensor& t) {
  return reinterpret_cast<std::int32_t*>(host(t).data()) + t.offset();
}
ArrayMap arr(const Tensor& t) { return ArrayMap(ptr(t), t.size()); }
MatrixMap mat(const Tensor& t) { return MatrixMap(ptr(t), t.rows(), t.cols()); }

// Philox bits for blocks [first, first + count) of a draw, written lane by lane into
// bits[4 * i + lane]: the same numbers as crbm_philox_block_at, computed a tile at a time in
// struct-of-arrays form so the compiler vectorizes the rounds.
constexpr int kTileBlocks = 64;        // 256 elements per tile
constexpr std::int64_t kDrawCost = 4;  // a random draw costs ~4 plain elementwise passes

void philox_tile(const RandomDraw& draw, std::uint64_t first, int count, crbm_u32* bits) {
  crbm_u32 c0[kTileBlocks], c1[kTileBlocks], c2[kTileBlocks], c3[kTileBlocks];
  for (int i = 0; i < count; ++i) {
    const std::uint64_t index = draw.offset + first + static_cast<std::uint64_t>(i);
    c0[i] = static_cast<crbm_u32>(index);
    c1[i] = static_cast<crbm_u32>(index >> 32);
    c2[i] = static_cast<crbm_u32>(draw.stream);
    c3[i] = static_cast<crbm_u32>(draw.stream >> 32);
  }
  crbm_u32 k0 = static_cast<crbm_u32>(draw.seed), k1 = static_cast<crbm_u32>(draw.seed >> 32);
  for (int round = 0; round < 10; ++round) {
    for (int i = 0; i < count; ++i) {
      const std::uint64_t p0 = std::uint64_t{0xD2511F53u} * c0[i];
      const std::uint64_t p1 = std::uint64_t{0xCD9E8D57u} * c2[i];
      const crbm_u32 n0 = static_cast<crbm_u32>(p1 >> 32) ^ c1[i] ^ k0;
      const crbm_u32 n2 = static_cast<crbm_u32>(p0 >> 32) ^ c3[i] ^ k1;
      c0[i] = n0;
      c1[i] = static_cast<crbm_u32>(p1);
      c2[i] = n2;
      c3[i] = static_cast<crbm_u32>(p0);
    }
    k0 += 0x9E3779B9u;
    k1 += 0xBB67AE85u;
  }
  for (int i = 0; i < count; ++i) {
    bits[4 * i] = c0[i];
    bits[4 * i + 1] = c1[i];
    bits[4 * i + 2] = c2[i];
    bits[4 * i + 3] = c3[i];
  }
}

// Runs visit(j0, n, bits) over tiles of a draw of n elements: elements [j0, j0 + n) with their
// Philox bits (bits[k] belongs to element j0 + k). Tiles are split over threads when large.
template <typename Visit>
void for_each_draw_tile(WorkerPool& pool, std::int64_t n, const RandomDraw& draw, Visit visit) {
  constexpr std::int64_t kTile = 4 * kTileBlocks;
  const std::int64_t tiles = (n + kTile - 1) / kTile;
  parallel_range(pool, tiles * kTile, kTile, kDrawCost, [&](std::int64_t e0, std::int64_t e1) {
    alignas(64) crbm_u32 bits[kTile];
    for (std::int64_t j0 = e0; j0 < std::min(e1, n); j0 += kTile) {
      const std::int64_t len = std::min(kTile, n - j0);
      philox_tile(draw, static_cast<std::uint64_t>(j0 / 4), static_cast<int>((len + 3) / 4), bits);
      visit(j0, len, bits);
    }
  });
}

// Which GEMM runs the products (BackendOptions::cpu_gemm, CRBM_CPU_GEMM). auto (the default):
// libxsmm for every product it can run (xsmm_can_run: a fixed rule of the shape, so a run is
// reproducible and a resume bit-exact) where crbm is built with it, Eigen for the rest, split by
// rows over the backend's threads with every other pass; xsmm: the same, refused where crbm has
// no libxsmm; eigen: Eigen for every product; openblas: OpenBLAS on its own threads, and then every
// other pass on the calling thread alone (two teams of spinning threads on the same cores slow
// each other down: a CD step took 9.9 ms with both, 6.4 with the pool alone). OpenBLAS's products
// alone are about as fast as Eigen's (10-15% faster or slower over a CD step's products here,
// with the machine's load), but it splits them its own way, which costs the passes around them.
enum class GemmChoice { kAuto, kEigen, kOpenblas };

GemmChoice gemm_choice(const std::string& choice) {
  if (choice.empty() || choice == "auto") return GemmChoice::kAuto;
  if (choice == "eigen") return GemmChoice::kEigen;
  if (choice == "openblas") return GemmChoice::kOpenblas;
  if (choice == "xsmm") {
#ifdef CRBM_WITH_XSMM
    return GemmChoice::kAuto;
#else
    throw InvalidArgument(
        "cpu_gemm 'xsmm': this crbm was built without libxsmm (install libxsmm-dev and "
        "configure with -DCRBM_XSMM=ON)");
#endif
  }
  throw InvalidArgument("cpu_gemm '" + choice + "' is not one of: auto, eigen, xsmm, openblas");
}

// Rows [r0, r1) of C = alpha op(A) op(B) + beta C, with Eigen on the calling thread.
void eigen_gemm_rows(Transpose ta, Transpose tb, float alpha, const Tensor& a, const Tensor& b,
                     float beta, const Tensor& c, std::int64_t r0, std::int64_t r1) {
  auto cm = mat(c).middleRows(r0, r1 - r0);
  const auto am = mat(a), bm = mat(b);
  if (beta == 0.0f)
    cm.setZero();
  else if (beta != 1.0f)
    cm *= beta;
  const bool tA = ta == Transpose::kYes, tB = tb == Transpose::kYes;
  if (!tA && !tB)
    cm.noalias() += alpha * am.middleRows(r0, r1 - r0) * bm;
  else if (tA && !tB)
    cm.noalias() += alpha * am.middleCols(r0, r1 - r0).transpose() * bm;
  else if (!tA && tB)
    cm.noalias() += alpha * am.middleRows(r0, r1 - r0) * bm.transpose();
  else
    cm.noalias() += alpha * am.middleCols(r0, r1 - r0).transpose() * bm.transpose();
}

// libxsmm (1.17) JIT-compiles a kernel per shape, for op(B) = B, alpha 1 and beta 0 or 1, with
// dimensions in its (32-bit) index type. On the reference CD step's shapes (bench_gemm_kernels;
// docs/performance.md) those ran 1.3-2.5x faster than Eigen. Another alpha (the gradients'
// 1 / batch) scales C's rows around the kernel (xsmm_gemm_rows), for alphas whose reciprocal is
// a normal float.
bool xsmm_can_run(Transpose tb, std::int64_t m, std::int64_t n, std::int64_t k, float alpha,
                  float beta) {
#ifdef CRBM_WITH_XSMM
  const float size = std::fabs(alpha);
  return tb == Transpose::kNo && size >= 1e-30f && size <= 1e30f &&
         (beta == 0.0f || beta == 1.0f) && std::max({m, n, k}) < (std::int64_t{1} << 30);
#else
  (void)tb, (void)m, (void)n, (void)k, (void)alpha, (void)beta;
  return false;
#endif
}

#ifdef CRBM_WITH_XSMM
// Rows [r0, r1) of C = alpha op(A) B + beta C with libxsmm's kernel for them; false if libxsmm
// has none. libxsmm is column-major: row-major C = op(A) B is column-major C^T = B^T op(A)^T,
// whose "A" is our B (n x k, leading dimension n) and "B" our op(A)'s rows (transposed when A is
// stored k x m). The kernel runs with alpha 1: for another alpha C's rows are scaled after it,
// and with beta 1 also by 1 / alpha before it (C = alpha (C / alpha + op(A) B)).
bool xsmm_gemm_rows(Transpose ta, float alpha_c, const Tensor& a, const Tensor& b, float beta,
                    const Tensor& c, std::int64_t r0, std::int64_t r1) {
  const bool tA = ta == Transpose::kYes;
  const libxsmm_blasint m = libxsmm_blasint(c.cols()), n = libxsmm_blasint(r1 - r0),
                        k = libxsmm_blasint(b.rows()), lda = libxsmm_blasint(b.cols()),
                        ldb = libxsmm_blasint(a.cols()), ldc = libxsmm_blasint(c.cols());
  const float alpha = 1.0f;
  const int flags = tA ? LIBXSMM_GEMM_FLAG_TRANS_B : LIBXSMM_GEMM_FLAG_NONE;
  const libxsmm_smmfunction kernel =
      libxsmm_smmdispatch(m, n, k, &lda, &ldb, &ldc, &alpha, &beta, &flags, nullptr);
  if (!kernel) return false;
  const float* rows = tA ? ptr(a) + r0 : ptr(a) + r0 * a.cols();
  Eigen::Map<Eigen::ArrayXf> part(ptr(c) + r0 * c.cols(), (r1 - r0) * c.cols());
  if (alpha_c != 1.0f && beta != 0.0f) part *= 1.0f / alpha_c;
  kernel(ptr(b), rows, ptr(c) + r0 * c.cols());
  if (alpha_c != 1.0f) part *= alpha_c;
  return true;
}
#endif

// Rows [r0, r1) of C = alpha op(A) op(B) + beta C: libxsmm's kernel when `xsmm` (and libxsmm
// has one for it), Eigen otherwise.
void gemm_rows(bool xsmm, Transpose ta, Transpose tb, float alpha, const Tensor& a, const Tensor& b,
               float beta, const Tensor& c, std::int64_t r0, std::int64_t r1) {
#ifdef CRBM_WITH_XSMM
  if (xsmm && xsmm_gemm_rows(ta, alpha, a, b, beta, c, r0, r1)) return;
#else
  (void)xsmm;
#endif
  eigen_gemm_rows(ta, tb, alpha, a, b, beta, c, r0, r1);
}

// Runs rows(r0, r1) over C's m rows, split over the pool like every other pass when the product
// is large enough (`flops`; `sum_rows`: the rows an A^T B sums over). Returns whether it split.
template <class Rows>
bool split_gemm_rows(WorkerPool& pool, std::int64_t m, double flops, std::int64_t sum_rows,
                     const Rows& rows) {
  const int parts = pool.threads();
  if (parts == 1 || flops < kSplitFlops || m < 2 * kMinRowsPerPart ||
      sum_rows < 2 * kMinRowsPerPart) {
    rows(std::int64_t{0}, m);
    return false;
  }
  const std::int64_t chunk = (m + parts - 1) / parts;
  pool.run(parts, [&](int p) {
    const std::int64_t r0 = std::min(m, p * chunk), r1 = std::min(m, r0 + chunk);
    if (r0 < r1) rows(r0, r1);
  });
  return true;
}

// C = alpha op(A) op(B) + beta C, C's rows split over the pool like every other pass; each part
// runs libxsmm's kernel when `xsmm` (and libxsmm has one for it), Eigen otherwise. Returns
// whether it was split.
bool pool_gemm(WorkerPool& pool, bool xsmm, Transpose ta, Transpose tb, float alpha,
               const Tensor& a, const Tensor& b, float beta, const Tensor& c, double flops) {
  // A^T B sums over the rows of A and B, which are the batch in the models' gradient products:
  // it splits only when the batch's own products (as many rows as A has) would, so that a
  // parameter's passes (its gradient, its update, the products that read it) split together.
  const std::int64_t sum_rows = ta == Transpose::kYes ? a.rows() : 2 * kMinRowsPerPart;
  return split_gemm_rows(pool, c.rows(), flops, sum_rows, [&](std::int64_t r0, std::int64_t r1) {
    gemm_rows(xsmm, ta, tb, alpha, a, b, beta, c, r0, r1);
  });
}

class CpuBackend final : public BackendImplementation {
 public:
  explicit CpuBackend(const BackendOptions& options)
      : options_(options),
        gemm_(gemm_choice(options.cpu_gemm)),
        pool_(gemm_ == GemmChoice::kOpenblas ? 1 : cpu_thread_count(options.cpu_threads)) {
#ifdef CRBM_WITH_XSMM
    static std::once_flag xsmm_ready;
    std::call_once(xsmm_ready, [] { libxsmm_init(); });
#endif
  }
  DeviceInfo device() const override { return cpu_device_info(options_); }

 protected:
  std::shared_ptr<Buffer> do_alloc(std::size_t bytes) override {
    return std::make_shared<HostBuffer>(owner(), bytes);
  }
  void do_upload(const Tensor& dst, const void* src, std::size_t bytes) override {
    std::memcpy(ptr(dst), src, bytes);
  }
  void do_download(const Tensor& src, void* dst, std::size_t bytes) override {
    std::memcpy(dst, ptr(src), bytes);
  }
  void do_copy(const Tensor& src, const Tensor& dst) override {
    count_launches();
    const float* from = ptr(src);
    float* to = ptr(dst);
    parallel_range(pool_, src.size(), src.cols(), 1, [&](std::int64_t i0, std::int64_t i1) {
      std::memcpy(to + i0, from + i0, static_cast<std::size_t>(i1 - i0) * 4);
    });
  }
  void do_fill(const Tensor& dst, float value) override {
    count_launches();
    float* to = ptr(dst);
    parallel_range(pool_, dst.size(), dst.cols(), 1,
                   [&](std::int64_t i0, std::int64_t i1) { std::fill(to + i0, to + i1, value); });
  }
  void do_synchronize() override {}

  void do_gemm(Transpose trans_a, Transpose trans_b, std::int64_t m, std::int64_t n, std::int64_t k,
               float alpha, const Tensor& a, const Tensor& b, float beta,
               const Tensor& c) override {
    count_launches();
    if (k == 0) {  // BLAS leaves C alone for k = 0; we define C = beta * C.
      host(c).rows_split = false;
      if (beta == 0.0f)
        arr(c).setZero();
      else
        arr(c) *= beta;
      return;
    }
    const double flops = 2.0 * double(m) * double(n) * double(k);
    if (gemm_ != GemmChoice::kOpenblas) {
      const bool xsmm = gemm_ == GemmChoice::kAuto && xsmm_can_run(trans_b, m, n, k, alpha, beta);
      host(c).rows_split = pool_gemm(pool_, xsmm, trans_a, trans_b, alpha, a, b, beta, c, flops);
      return;
    }
    host(c).rows_split = false;
    cblas_sgemm(CblasRowMajor, trans_a == Transpose::kYes ? CblasTrans : CblasNoTrans,
                trans_b == Transpose::kYes ? CblasTrans : CblasNoTrans, static_cast<int>(m),
                static_cast<int>(n), static_cast<int>(k), alpha, ptr(a), static_cast<int>(a.cols()),
                ptr(b), static_cast<int>(b.cols()), beta, ptr(c), static_cast<int>(c.cols()));
  }

  void do_gemm_groups(const std::vector<std::int64_t>& starts, const Tensor& a,
                      const std::vector<Tensor>& b, float beta, const Tensor& c) override {
    if (gemm_ == GemmChoice::kOpenblas || a.cols() == 0) {
      BackendImplementation::do_gemm_groups(starts, a, b, beta, c);
      return;
    }
    count_launches();
    const std::int64_t m = c.rows(), n = c.cols(), k = a.cols();
    const bool xsmm =
        gemm_ == GemmChoice::kAuto && xsmm_can_run(Transpose::kNo, m, n, k, 1.0f, beta);
    // Each part of C's rows runs the pieces of the groups that fall in it, so the rows land on
    // the threads every other pass of the batch puts them on.
    host(c).rows_split = split_gemm_rows(
        pool_, m, 2.0 * double(m) * double(n) * double(k), 2 * kMinRowsPerPart,
        [&](std::int64_t r0, std::int64_t r1) {
          for (std::size_t g = 0; g < b.size(); ++g) {
            const std::int64_t s = std::max(r0, starts[g]);
            const std::int64_t e = std::min(r1, g + 1 < b.size() ? starts[g + 1] : m);
            if (s < e)
              gemm_rows(xsmm, Transpose::kNo, Transpose::kNo, 1.0f, a, b[g], beta, c, s, e);
          }
        });
  }

  void do_axpby(float alpha, const Tensor& x, float beta, const Tensor& y) override {
    count_launches();
    const float* xs = ptr(x);
    float* ys = ptr(y);
    parallel_range(pool_, y.size(), y.cols(), 1, [&](std::int64_t i0, std::int64_t i1) {
      Eigen::Map<Eigen::ArrayXf> yy(ys + i0, i1 - i0);
      Eigen::Map<const Eigen::ArrayXf> xx(xs + i0, i1 - i0);
      if (alpha == 0.0f) {
        if (beta == 0.0f)
          yy.setZero();
        else
          yy *= beta;
      } else if (beta == 0.0f) {
        yy = alpha * xx;
      } else {
        yy = alpha * xx + beta * yy;
      }
    });
  }

  void do_hadamard(const Tensor& a, const Tensor& b, const Tensor& out) override {
    count_launches();
    const float* as = ptr(a);
    const float* bs = ptr(b);
    float* os = ptr(out);
    parallel_range(pool_, out.size(), out.cols(), 1, [&](std::int64_t i0, std::int64_t i1) {
      for (std::int64_t i = i0; i < i1; ++i) os[i] = as[i] * bs[i];
    });
  }

  void do_add_row_vector(const Tensor& x, const Tensor& row, float alpha) override {
    count_launches();
    const auto r = mat(row);
    parallel_range(pool_, x.rows(), 1, x.cols(), [&](std::int64_t r0, std::int64_t r1) {
      auto xm = mat(x).middleRows(r0, r1 - r0);
      if (alpha == 1.0f)
        xm.rowwise() += r.row(0);
      else
        xm.rowwise() += alpha * r.row(0);
    });
  }

  void do_sigmoid(const Tensor& x, const Tensor* bias, const Tensor& out) override {
    count_launches();
    const std::int64_t cols = x.cols();
    const float* xs = ptr(x);
    const float* bs = bias ? ptr(*bias) : nullptr;
    float* os = ptr(out);
    parallel_range(pool_, x.rows(), 1, 4 * x.cols(), [&](std::int64_t r0, std::int64_t r1) {
      for (std::int64_t r = r0; r < r1; ++r) {
        // Eigen's vectorized exp, as in do_bias_sigmoid_bernoulli (a scalar std::exp per element
        // cost 2 ns here).
        Eigen::Map<const Eigen::ArrayXf> xr(xs + r * cols, cols);
        Eigen::Map<Eigen::ArrayXf> orow(os + r * cols, cols);
        if (bs) {
          orow = 1.0f / (1.0f + (-(xr + Eigen::Map<const Eigen::ArrayXf>(bs, cols))).exp());
        } else {
          orow = 1.0f / (1.0f + (-xr).exp());
        }
      }
    });
  }

  void do_bias_sigmoid_bernoulli(const Tensor& x, const Tensor* bias, const Tensor& prob,
                                 const Tensor& sample, RandomDraw draw) override {
    count_launches();
    const std::int64_t cols = x.cols();
    const float* xs = ptr(x);
    const float* bs = bias ? ptr(*bias) : nullptr;
    float* ps = ptr(prob);
    float* ss = ptr(sample);
    for_each_draw_tile(
        pool_, x.size(), draw, [&](std::int64_t j0, std::int64_t len, const crbm_u32* bits) {
          alignas(64) float t[4 * kTileBlocks];
          if (bs) {
            for (std::int64_t k = 0, c = j0 % cols; k < len; ++k, c = c + 1 == cols ? 0 : c + 1) {
              t[k] = -(xs[j0 + k] + bs[c]);
            }
          } else {
            for (std::int64_t k = 0; k < len; ++k) t[k] = -xs[j0 + k];
          }
          Eigen::Map<Eigen::ArrayXf> tt(t, len);
          tt = 1.0f / (1.0f + tt.exp());  // vectorized exp
          for (std::int64_t k = 0; k < len; ++k) {
            ps[j0 + k] = t[k];
            ss[j0 + k] = crbm_uniform_from_bits(bits[k]) < t[k] ? 1.0f : 0.0f;
          }
        });
  }

  void do_softplus(const Tensor& x, const Tensor& out) override {
    count_launches();
    const float* xs = ptr(x);
    float* os = ptr(out);
    for (std::int64_t i = 0; i < x.size(); ++i) {
      const float v = xs[i];  // max(v, 0) + log1p(exp(-|v|)): no overflow for large |v|
      os[i] = std::max(v, 0.0f) + std::log1p(std::exp(-std::fabs(v)));
    }
  }

  void do_momentum_update(const Tensor& value, const Tensor& gradient, const Tensor& increment,
                          float rate, float momentum, float decay) override {
    count_launches();
    float* w = ptr(value);
    const float* g = ptr(gradient);
    float* inc = ptr(increment);
    // Split only when the products that made the gradient were (so, most likely, the products
    // that read the parameter are too): at batch 1 they run on the calling thread, and a split
    // update would hand half of every parameter to the other core and back at each step (a CD
    // step at batch 1 took 0.60 ms on two threads, 0.42 on one).
    const std::int64_t cost = host(gradient).rows_split ? 1 : 0;
    parallel_range(pool_, value.size(), value.cols(), cost, [&](std::int64_t i0, std::int64_t i1) {
      for (std::int64_t i = i0; i < i1; ++i) {
        inc[i] = momentum * inc[i] + rate * (g[i] - decay * w[i]);
        w[i] += inc[i];
      }
    });
  }

  void do_transpose(const Tensor& a, const Tensor& out) override {
    count_launches();
    const auto in = mat(a);
    auto o = mat(out);
    // out's rows split over the pool: each part reads a band of a's columns.
    parallel_range(pool_, out.rows(), 1, out.cols(), [&](std::int64_t r0, std::int64_t r1) {
      o.middleRows(r0, r1 - r0) = in.middleCols(r0, r1 - r0).transpose();
    });
  }

  void do_shift_history(const Tensor& past, const Tensor& frame, const Tensor& out) override {
    count_launches();
    const std::int64_t width = past.cols(), d = frame.cols();
    for (std::int64_t i = 0; i < past.rows(); ++i) {
      float* o = ptr(out) + i * width;
      std::memcpy(o, ptr(past) + i * width + d, static_cast<std::size_t>(width - d) * 4);
      std::memcpy(o + width - d, ptr(frame) + i * d, static_cast<std::size_t>(d) * 4);
    }
  }

  void do_row_outer(const Tensor& a, const Tensor& b, const Tensor& out) override {
    count_launches();
    const std::int64_t n = a.cols(), m = b.cols();
    for (std::int64_t r = 0; r < a.rows(); ++r) {
      const float* ar = ptr(a) + r * n;
      const float* br = ptr(b) + r * m;
      float* o = ptr(out) + r * n * m;
      for (std::int64_t i = 0; i < n; ++i) {
        for (std::int64_t k = 0; k < m; ++k) o[i * m + k] = ar[i] * br[k];
      }
    }
  }

  void do_row_contract(const Tensor& t, const Tensor& b, const Tensor& out) override {
    count_launches();
    const std::int64_t n = out.cols(), m = b.cols();
    for (std::int64_t r = 0; r < t.rows(); ++r) {
      const float* tr = ptr(t) + r * n * m;
      const float* br = ptr(b) + r * m;
      float* o = ptr(out) + r * n;
      for (std::int64_t i = 0; i < n; ++i) {
        float acc = 0.0f;  // in k order, as the OpenCL kernel sums
        for (std::int64_t k = 0; k < m; ++k) acc += tr[i * m + k] * br[k];
        o[i] = acc;
      }
    }
  }

  void do_column_sums(const Tensor& x, const Tensor& out, float alpha, float beta) override {
    count_launches();
    // Split by columns: each column's sum is the same on any number of threads.
    parallel_range(pool_, x.cols(), 16, x.rows(), [&](std::int64_t c0, std::int64_t c1) {
      auto o = mat(out).middleCols(c0, c1 - c0);
      const auto xs = mat(x).middleCols(c0, c1 - c0);
      if (beta == 0.0f) {
        o.noalias() = alpha * xs.colwise().sum();
      } else {
        o = alpha * xs.colwise().sum() + beta * o;
      }
    });
  }

  void do_sum_squares(const Tensor& a, const Tensor* b, const Tensor& out) override {
    count_launches();
    ptr(out)[0] = b ? (arr(a) - arr(*b)).square().sum() : arr(a).square().sum();
  }

  void do_uniform(const Tensor& out, RandomDraw draw) override {
    count_launches();
    float* os = ptr(out);
    for_each_draw_tile(pool_, out.size(), draw,
                       [&](std::int64_t j0, std::int64_t len, const crbm_u32* bits) {
                         for (std::int64_t k = 0; k < len; ++k)
                           os[j0 + k] = crbm_uniform_from_bits(bits[k]);
                       });
  }

  void do_bernoulli(const Tensor& prob, const Tensor& out, RandomDraw draw) override {
    count_launches();
    const float* ps = ptr(prob);
    float* os = ptr(out);
    for_each_draw_tile(pool_, out.size(), draw,
                       [&](std::int64_t j0, std::int64_t len, const crbm_u32* bits) {
                         for (std::int64_t k = 0; k < len; ++k) {
                           os[j0 + k] = crbm_uniform_from_bits(bits[k]) < ps[j0 + k] ? 1.0f : 0.0f;
                         }
                       });
  }

  void do_gaussian(const Tensor& out, float mean, float stddev, bool accumulate,
                   RandomDraw draw) override {
    count_launches();
    float* os = ptr(out);
    for_each_draw_tile(
        pool_, out.size(), draw, [&](std::int64_t j0, std::int64_t len, const crbm_u32* bits) {
          // Element 2p and 2p+1 are the cos and sin of Box-Muller pair p (bits 2p, 2p+1), each pair
          // once, in a loop the compiler vectorizes (same bits: no contraction, exact negations).
          alignas(64) float z[4 * kTileBlocks];
          const std::int64_t pairs = (len + 1) / 2;
          for (std::int64_t p = 0; p < pairs; ++p)
            crbm_gaussian_pair(bits[2 * p], bits[2 * p + 1], &z[2 * p], &z[2 * p + 1]);
          float* o = os + j0;
          if (accumulate) {
            for (std::int64_t k = 0; k < len; ++k) o[k] = o[k] + stddev * z[k];
          } else {
            for (std::int64_t k = 0; k < len; ++k) o[k] = mean + stddev * z[k];
          }
        });
  }

  void do_gather_rows(const Tensor& data, const Tensor& index, const Tensor& out) override {
    count_launches();
    gather(pool_, data, index, 1, 0, out);
  }

  void do_gather_history(const Tensor& data, const Tensor& index, int order,
                         const Tensor& out) override {
    count_launches();
    gather(pool_, data, index, order, order, out);
  }

 private:
  BackendOptions options_;
  GemmChoice gemm_;
  WorkerPool pool_;
  // out(i, k*D..) = data(index(i) - back + k, :) for k < count; rows outside data become NaN.
  static void gather(WorkerPool& pool, const Tensor& data, const Tensor& index, int count, int back,
                     const Tensor& out) {
    const std::int64_t d = data.cols();
    const std::int32_t* idx = iptr(index);
    const float* src = ptr(data);
    float* dst = ptr(out);
    parallel_range(pool, out.rows(), 1, out.cols(), [&](std::int64_t r0, std::int64_t r1) {
      for (std::int64_t i = r0; i < r1; ++i) {
        for (int k = 0; k < count; ++k) {
          const std::int64_t frame = static_cast<std::int64_t>(idx[i]) - back + k;
          float* o = dst + (i * count + k) * d;
          if (frame < 0 || frame >= data.rows()) {
            std::fill(o, o + d, std::numeric_limits<float>::quiet_NaN());
          } else {
            std::memcpy(o, src + frame * d, static_cast<std::size_t>(d) * 4);
          }
        }
      }
    });
  }
};

std::string cpu_model_name() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  }
  return "host CPU";
}

}  // namespace

std::unique_ptr<Backend> create_cpu_backend(const BackendOptions& options) {
  return std::make_unique<Backend>("cpu", std::make_unique<CpuBackend>(options));
}

DeviceInfo cpu_device_info(const BackendOptions& options) {
  DeviceInfo info;
  info.backend = "cpu";
  info.index = 0;
  static const std::string model = cpu_model_name();
  info.name = model;
  info.platform = "host";
  info.kind = "CPU";
  info.compute_units = cpu_thread_count(options.cpu_threads);
  info.version = "Eigen " + std::to_string(EIGEN_WORLD_VERSION) + "." +
                 std::to_string(EIGEN_MAJOR_VERSION) + "." + std::to_string(EIGEN_MINOR_VERSION) +
                 ", " + openblas_get_config();
  return info;
}

}  // namespace crbm
