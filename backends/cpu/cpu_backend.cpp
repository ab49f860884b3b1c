// CPU backend. GEMMs go to OpenBLAS, which is faster than Eigen's own GEMM at the model's shapes
// on these machines (DESIGN.md, "The CPU backend's GEMM"); Eigen maps do the elementwise passes,
// split over OpenMP threads when a pass is large enough to pay for the fork.
#include "cpu/cpu_backend.hpp"

#include <cblas.h>
#include <omp.h>

#include <Eigen/Core>
#include <algorithm>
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

// Elementwise passes below this many elements run on one thread: forking costs more.
constexpr std::int64_t kParallelThreshold = 1 << 16;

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

inline float sigmoid_scalar(float x) { return 1.0f / (1.0f + std::exp(-x)); }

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

// Visits every element j of a random draw of n elements with its Philox block, 4 at a time.
template <typename Visit>
void for_each_draw(std::int64_t n, RandomDraw draw, Visit visit) {
  const std::int64_t blocks = (n + 3) / 4;
  parallel_range(blocks, 16, [&](std::int64_t b0, std::int64_t b1) {
    for (std::int64_t b = b0; b < b1; ++b) {
      const crbm_philox_block block =
          crbm_philox_block_at(draw.seed, draw.stream, draw.offset + static_cast<crbm_u64>(b));
      const std::int64_t j0 = 4 * b;
      const int lanes = static_cast<int>(std::min<std::int64_t>(4, n - j0));
      for (int lane = 0; lane < lanes; ++lane) visit(j0 + lane, block, lane);
    }
  });
}

class CpuBackend final : public Backend {
 public:
  CpuBackend() : Backend("cpu") {}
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
        const float* xr = xs + r * cols;
        float* orow = os + r * cols;
        for (std::int64_t c = 0; c < cols; ++c) {
          orow[c] = sigmoid_scalar(bs ? xr[c] + bs[c] : xr[c]);
        }
      }
    });
  }

  void do_bias_sigmoid_bernoulli(const Tensor& x, const Tensor& bias, const Tensor& prob,
                                 const Tensor& sample, RandomDraw draw) override {
    count_launches();
    const std::int64_t cols = x.cols();
    const float* xs = ptr(x);
    const float* bs = ptr(bias);
    float* ps = ptr(prob);
    float* ss = ptr(sample);
    for_each_draw(x.size(), draw, [&](std::int64_t j, const crbm_philox_block& blk, int lane) {
      const float p = sigmoid_scalar(xs[j] + bs[j % cols]);
      ps[j] = p;
      ss[j] = crbm_uniform_from_bits(blk.x[lane]) < p ? 1.0f : 0.0f;
    });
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
    for_each_draw(out.size(), draw, [&](std::int64_t j, const crbm_philox_block& blk, int lane) {
      os[j] = crbm_uniform_from_bits(blk.x[lane]);
    });
  }

  void do_bernoulli(const Tensor& prob, const Tensor& out, RandomDraw draw) override {
    count_launches();
    const float* ps = ptr(prob);
    float* os = ptr(out);
    for_each_draw(out.size(), draw, [&](std::int64_t j, const crbm_philox_block& blk, int lane) {
      os[j] = crbm_uniform_from_bits(blk.x[lane]) < ps[j] ? 1.0f : 0.0f;
    });
  }

  void do_gaussian(const Tensor& out, float mean, float stddev, bool accumulate,
                   RandomDraw draw) override {
    count_launches();
    float* os = ptr(out);
    for_each_draw(out.size(), draw, [&](std::int64_t j, const crbm_philox_block& blk, int lane) {
      const float z = stddev * crbm_gaussian_from_block(blk, lane);
      os[j] = accumulate ? os[j] + z : mean + z;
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
