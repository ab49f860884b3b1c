// CPU backend. GEMMs go to OpenBLAS, which is faster than Eigen's own GEMM at the model's shapes
// on these machines (DESIGN.md, "The CPU backend's GEMM"); Eigen maps do the elementwise passes,
// split over OpenMP threads when a pass is large enough to pay for the fork.
#include "cpu/cpu_backend.hpp"

#include <cblas.h>
#include <omp.h>

// Eigen must not start OpenMP threads of its own inside products (see kParallelThreshold).
#define EIGEN_DONT_PARALLELIZE
#include <Eigen/Core>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <new>

#include "crbm/error.hpp"
#include "philox.h"

namespace crbm {
namespace {

using MatrixMap = Eigen::Map<Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
using ArrayMap = Eigen::Map<Eigen::ArrayXf>;

// Elementwise passes below this many elements run on one thread. OpenMP workers spin after a
// parallel region and then steal the cores from OpenBLAS's own threads: at the model's sizes
// (1e4-1e6 elements) a parallel pass made the FCRBM CD-10 step 4x slower (50.9 ms against
// 12.0 ms single-threaded, bench_training), so only very large passes use OpenMP.
constexpr std::int64_t kParallelThreshold = std::int64_t{1} << 22;

class HostBuffer final : public Buffer {
 public:
  HostBuffer(const Backend* owner, std::size_t bytes) : Buffer(owner, bytes) {
    const std::size_t rounded = (bytes + 63) / 64 * 64;
    data_ = static_cast<float*>(std::aligned_alloc(64, rounded));
    if (!data_) throw std::bad_alloc();
  }
  ~HostBuffer() override { std::free(data_); }
  float* data() const { return data_; }

 private:
  float* data_;
};

float* ptr(const Tensor& t) {
  return static_cast<HostBuffer*>(t.buffer())->data() + t.offset();
}
std::int32_t* iptr(const Tensor& t) {
  return reinterpret_cast<std::int32_t*>(static_cast<HostBuffer*>(t.buffer())->data()) + t.offset();
}
ArrayMap arr(const Tensor& t) { return ArrayMap(ptr(t), t.size()); }
MatrixMap mat(const Tensor& t) { return MatrixMap(ptr(t), t.rows(), t.cols()); }

// Runs body(begin, end) over [0, n) in contiguous chunks, one per thread when n is large.
template <typename Body>
void parallel_range(std::int64_t n, std::int64_t grain, Body body) {
  if (n < kParallelThreshold) {
    body(std::int64_t{0}, n);
    return;
  }
#pragma omp parallel
  {
    const std::int64_t threads = omp_get_num_threads();
    const std::int64_t t = omp_get_thread_num();
    std::int64_t chunk = (n + threads - 1) / threads;
    chunk = (chunk + grain - 1) / grain * grain;
    const std::int64_t begin = std::min(n, t * chunk);
    const std::int64_t end = std::min(n, begin + chunk);
    if (begin < end) body(begin, end);
  }
}

// Philox bits for blocks [first, first + count) of a draw, written lane by lane into
// bits[4 * i + lane]: the same numbers as crbm_philox_block_at, computed a tile at a time in
// struct-of-arrays form so the compiler vectorizes the rounds.
constexpr int kTileBlocks = 64;  // 256 elements per tile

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
void for_each_draw_tile(std::int64_t n, const RandomDraw& draw, Visit visit) {
  constexpr std::int64_t kTile = 4 * kTileBlocks;
  const std::int64_t tiles = (n + kTile - 1) / kTile;
  parallel_range(tiles * kTile, kTile, [&](std::int64_t e0, std::int64_t e1) {
    alignas(64) crbm_u32 bits[kTile];
    for (std::int64_t j0 = e0; j0 < std::min(e1, n); j0 += kTile) {
      const std::int64_t len = std::min(kTile, n - j0);
      philox_tile(draw, static_cast<std::uint64_t>(j0 / 4), static_cast<int>((len + 3) / 4), bits);
      visit(j0, len, bits);
    }
  });
}

// Which GEMM runs a product. OpenBLAS's threads pay off on large products but cost several
// microseconds of start-up on small ones, where Eigen on the calling thread is much faster (a
// generated frame is ~900 products of one row: 870 against 160 frames/s). CRBM_CPU_GEMM=
// auto (default: Eigen below kEigenFlops, OpenBLAS above), openblas, or eigen.
enum class GemmChoice { kAuto, kOpenblas, kEigen };

// Products below this many FLOPs go to Eigen under `auto`. When OpenBLAS runs an older kernel
// than the vector units Eigen was compiled for (e.g. OPENBLAS_CORETYPE=Haswell on an AVX-512
// CPU), Eigen on one thread beats it up to the model's mid-size products (100x200x600: 142
// against 125 GFLOP/s here), so the threshold rises; with OpenBLAS's own kernel it wins above
// a few MFLOP (208 against 142).
double eigen_flops_limit() {
#if defined(EIGEN_VECTORIZE_AVX512)
  // OpenBLAS kernels for AVX-512 machines; any other name is an older kernel.
  std::string core = openblas_get_corename();
  for (auto& ch : core) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  bool avx512_kernel = false;
  for (const char* name : {"skylakex", "cooperlake", "sapphire", "zen"}) {
    avx512_kernel = avx512_kernel || core.find(name) != std::string::npos;
  }
  if (!avx512_kernel) return 6.4e7;
#endif
  return 4e6;
}

GemmChoice gemm_choice() {
  const char* env = std::getenv("CRBM_CPU_GEMM");
  if (!env || !*env || std::string(env) == "auto") return GemmChoice::kAuto;
  if (std::string(env) == "openblas") return GemmChoice::kOpenblas;
  if (std::string(env) == "eigen") return GemmChoice::kEigen;
  throw InvalidArgument(std::string("CRBM_CPU_GEMM='") + env + "' is not one of: auto, openblas, eigen");
}

void eigen_gemm(Transpose ta, Transpose tb, float alpha, const Tensor& a, const Tensor& b, float beta,
                const Tensor& c) {
  auto cm = mat(c);
  const auto am = mat(a), bm = mat(b);
  if (beta == 0.0f) cm.setZero(); else if (beta != 1.0f) cm *= beta;
  const bool tA = ta == Transpose::kYes, tB = tb == Transpose::kYes;
  if (!tA && !tB) cm.noalias() += alpha * am * bm;
  else if (tA && !tB) cm.noalias() += alpha * am.transpose() * bm;
  else if (!tA && tB) cm.noalias() += alpha * am * bm.transpose();
  else cm.noalias() += alpha * am.transpose() * bm.transpose();
}

class CpuBackend final : public Backend {
 public:
  CpuBackend() : Backend("cpu"), gemm_(gemm_choice()), eigen_limit_(eigen_flops_limit()) {}
  DeviceInfo device() const override { return cpu_device_info(); }

 protected:
  std::shared_ptr<Buffer> do_alloc(std::size_t bytes) override {
    return std::make_shared<HostBuffer>(this, bytes);
  }
  void do_upload(const Tensor& dst, const void* src, std::size_t bytes) override {
    std::memcpy(ptr(dst), src, bytes);
  }
  void do_download(const Tensor& src, void* dst, std::size_t bytes) override {
    std::memcpy(dst, ptr(src), bytes);
  }
  void do_copy(const Tensor& src, const Tensor& dst) override {
    count_launches();
    std::memcpy(ptr(dst), ptr(src), static_cast<std::size_t>(src.size()) * 4);
  }
  void do_fill(const Tensor& dst, float value) override {
    count_launches();
    arr(dst).setConstant(value);
  }
  void do_synchronize() override {}

  void do_gemm(Transpose trans_a, Transpose trans_b, std::int64_t m, std::int64_t n,
               std::int64_t k, float alpha, const Tensor& a, const Tensor& b, float beta,
               const Tensor& c) override {
    count_launches();
    if (k == 0) {  // BLAS leaves C alone for k = 0; we define C = beta * C.
      if (beta == 0.0f) arr(c).setZero(); else arr(c) *= beta;
      return;
    }
    const bool eigen = gemm_ == GemmChoice::kEigen ||
                       (gemm_ == GemmChoice::kAuto && 2.0 * double(m) * double(n) * double(k) < eigen_limit_);
    if (eigen) {
      eigen_gemm(trans_a, trans_b, alpha, a, b, beta, c);
      return;
    }
    cblas_sgemm(CblasRowMajor, trans_a == Transpose::kYes ? CblasTrans : CblasNoTrans,
                trans_b == Transpose::kYes ? CblasTrans : CblasNoTrans, static_cast<int>(m),
                static_cast<int>(n), static_cast<int>(k), alpha, ptr(a), static_cast<int>(a.cols()),
                ptr(b), static_cast<int>(b.cols()), beta, ptr(c), static_cast<int>(c.cols()));
  }

  void do_axpby(float alpha, const Tensor& x, float beta, const Tensor& y) override {
    count_launches();
    const float* xs = ptr(x);
    float* ys = ptr(y);
    parallel_range(y.size(), 64, [&](std::int64_t i0, std::int64_t i1) {
      Eigen::Map<Eigen::ArrayXf> yy(ys + i0, i1 - i0);
      Eigen::Map<const Eigen::ArrayXf> xx(xs + i0, i1 - i0);
      if (alpha == 0.0f) {
        if (beta == 0.0f) yy.setZero(); else yy *= beta;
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
    parallel_range(out.size(), 64, [&](std::int64_t i0, std::int64_t i1) {
      for (std::int64_t i = i0; i < i1; ++i) os[i] = as[i] * bs[i];
    });
  }

  void do_add_row_vector(const Tensor& x, const Tensor& row, float alpha) override {
    count_launches();
    auto xm = mat(x);
    const auto r = mat(row);
    if (alpha == 1.0f) xm.rowwise() += r.row(0); else xm.rowwise() += alpha * r.row(0);
  }

  void do_sigmoid(const Tensor& x, const Tensor* bias, const Tensor& out) override {
    count_launches();
    const std::int64_t cols = x.cols();
    const float* xs = ptr(x);
    const float* bs = bias ? ptr(*bias) : nullptr;
    float* os = ptr(out);
    parallel_range(x.rows(), 1, [&](std::int64_t r0, std::int64_t r1) {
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
    for_each_draw_tile(x.size(), draw, [&](std::int64_t j0, std::int64_t len, const crbm_u32* bits) {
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
    parallel_range(value.size(), 64, [&](std::int64_t i0, std::int64_t i1) {
      for (std::int64_t i = i0; i < i1; ++i) {
        inc[i] = momentum * inc[i] + rate * (g[i] - decay * w[i]);
        w[i] += inc[i];
      }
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
    auto o = mat(out);
    if (beta == 0.0f) {
      o.noalias() = alpha * mat(x).colwise().sum();
    } else {
      o = alpha * mat(x).colwise().sum() + beta * o;
    }
  }

  void do_sum_squares(const Tensor& a, const Tensor* b, const Tensor& out) override {
    count_launches();
    ptr(out)[0] = b ? (arr(a) - arr(*b)).square().sum() : arr(a).square().sum();
  }

  void do_uniform(const Tensor& out, RandomDraw draw) override {
    count_launches();
    float* os = ptr(out);
    for_each_draw_tile(out.size(), draw, [&](std::int64_t j0, std::int64_t len, const crbm_u32* bits) {
      for (std::int64_t k = 0; k < len; ++k) os[j0 + k] = crbm_uniform_from_bits(bits[k]);
    });
  }

  void do_bernoulli(const Tensor& prob, const Tensor& out, RandomDraw draw) override {
    count_launches();
    const float* ps = ptr(prob);
    float* os = ptr(out);
    for_each_draw_tile(out.size(), draw, [&](std::int64_t j0, std::int64_t len, const crbm_u32* bits) {
      for (std::int64_t k = 0; k < len; ++k) {
        os[j0 + k] = crbm_uniform_from_bits(bits[k]) < ps[j0 + k] ? 1.0f : 0.0f;
      }
    });
  }

  void do_gaussian(const Tensor& out, float mean, float stddev, bool accumulate,
                   RandomDraw draw) override {
    count_launches();
    float* os = ptr(out);
    for_each_draw_tile(out.size(), draw, [&](std::int64_t j0, std::int64_t len, const crbm_u32* bits) {
      // Element 2p and 2p+1 are the cos and sin of Box-Muller pair p (bits 2p, 2p+1), each pair
      // once, in a loop the compiler vectorizes (same bits: no contraction, exact negations).
      alignas(64) float z[4 * kTileBlocks];
      const std::int64_t pairs = (len + 1) / 2;
      for (std::int64_t p = 0; p < pairs; ++p) crbm_gaussian_pair(bits[2 * p], bits[2 * p + 1], &z[2 * p], &z[2 * p + 1]);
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
    gather(data, index, 1, 0, out);
  }

  void do_gather_history(const Tensor& data, const Tensor& index, int order,
                         const Tensor& out) override {
    count_launches();
    gather(data, index, order, order, out);
  }

 private:
  GemmChoice gemm_;
  double eigen_limit_;
  // out(i, k*D..) = data(index(i) - back + k, :) for k < count; rows outside data become NaN.
  static void gather(const Tensor& data, const Tensor& index, int count, int back,
                     const Tensor& out) {
    const std::int64_t d = data.cols();
    const std::int32_t* idx = iptr(index);
    const float* src = ptr(data);
    float* dst = ptr(out);
    for (std::int64_t i = 0; i < out.rows(); ++i) {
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

std::unique_ptr<Backend> create_cpu_backend() { return std::make_unique<CpuBackend>(); }

DeviceInfo cpu_device_info() {
  DeviceInfo info;
  info.backend = "cpu";
  info.index = 0;
  static const std::string model = cpu_model_name();
  info.name = model;
  info.platform = "host";
  info.kind = "CPU";
  info.compute_units = omp_get_max_threads();
  info.version = "Eigen " + std::to_string(EIGEN_WORLD_VERSION) + "." +
                 std::to_string(EIGEN_MAJOR_VERSION) + "." + std::to_string(EIGEN_MINOR_VERSION) +
                 ", " + openblas_get_config();
  return info;
}

}  // namespace crbm
