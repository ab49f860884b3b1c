// What a backend implementer writes (the built-in CPU backend, the OpenCL plugin): the device's
// operations behind Backend's checked public methods. Not part of the user API: it is installed
// only with the "implementer" component (cmake --install BUILD --component implementer), beside
// crbm/impl/plugin.hpp, the plugin ABI.
//
// Backend has already checked every argument (shapes, element types, ownership, aliasing) and
// counted the call when a do_* method runs; sizes are never zero there.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "crbm/backend.hpp"
#include "crbm/export.hpp"
#include "crbm/instrumentation.hpp"

namespace crbm {

class CRBM_API BackendImplementation {
 public:
  virtual ~BackendImplementation();
  BackendImplementation(const BackendImplementation&) = delete;
  BackendImplementation& operator=(const BackendImplementation&) = delete;

  /// The device this backend runs on.
  virtual DeviceInfo device() const = 0;
  /// A backend-specific extra by name, or nullptr (the default).
  virtual void* get_proc_address(const char* name);
  /// The Backend this implements (set when the Backend is made): the owner of its buffers.
  Backend* owner() const { return owner_; }
  /// The counters (crbm::counters(backend) reads them).
  const BackendCounters& counters() const { return counters_; }

 protected:
  BackendImplementation() = default;

  /// Kernel launches are counted by the implementations (a reduction may take two).
  void count_launches(std::uint64_t n = 1) { counters_.launches += n; }
  /// For device memory a backend allocates on its own (scratch buffers), beside alloc()'s.
  void count_allocation(std::size_t bytes) {
    ++counters_.allocations;
    counters_.allocated_bytes += bytes;
  }

  virtual std::shared_ptr<Buffer> do_alloc(std::size_t bytes) = 0;
  virtual void do_upload(const Tensor& dst, const void* src, std::size_t bytes) = 0;
  virtual void do_download(const Tensor& src, void* dst, std::size_t bytes) = 0;
  virtual void do_copy(const Tensor& src, const Tensor& dst) = 0;
  virtual void do_fill(const Tensor& dst, float value) = 0;
  virtual void do_synchronize() = 0;
  virtual void do_gemm(Transpose trans_a, Transpose trans_b, std::int64_t m, std::int64_t n,
                       std::int64_t k, float alpha, const Tensor& a, const Tensor& b, float beta,
                       const Tensor& c) = 0;
  /// Backend::gemm_groups; this default runs one do_gemm per group on row views.
  virtual void do_gemm_groups(const std::vector<std::int64_t>& starts, const Tensor& a,
                              const std::vector<Tensor>& b, float beta, const Tensor& c);
  virtual void do_axpby(float alpha, const Tensor& x, float beta, const Tensor& y) = 0;
  virtual void do_hadamard(const Tensor& a, const Tensor& b, const Tensor& out) = 0;
  virtual void do_add_row_vector(const Tensor& x, const Tensor& row, float alpha) = 0;
  virtual void do_sigmoid(const Tensor& x, const Tensor* bias, const Tensor& out) = 0;
  /// bias may be null (no bias).
  virtual void do_bias_sigmoid_bernoulli(const Tensor& x, const Tensor* bias, const Tensor& prob,
                                         const Tensor& sample, RandomDraw draw) = 0;
  /// The fused Gibbs half-sweep, `steps` times (gate, out_bias null: none). This default runs
  /// each step as GEMMs and elementwise passes, with out as the scratch of x .* gate; backends
  /// override it for few rows.
  virtual void do_gibbs_hidden(const Tensor& x, const Tensor* gate, Transpose trans_w,
                               const Tensor& w, const Tensor& bias, const Tensor& prob,
                               const Tensor& sample, RandomDraw draw, const Tensor& out,
                               const Tensor* out_bias, int steps);
  virtual void do_softplus(const Tensor& x, const Tensor& out) = 0;
  virtual void do_momentum_update(const Tensor& value, const Tensor& gradient,
                                  const Tensor& increment, float rate, float momentum,
                                  float decay) = 0;
  virtual void do_transpose(const Tensor& a, const Tensor& out) = 0;
  virtual void do_shift_history(const Tensor& past, const Tensor& frame, const Tensor& out) = 0;
  virtual void do_row_outer(const Tensor& a, const Tensor& b, const Tensor& out) = 0;
  virtual void do_row_contract(const Tensor& t, const Tensor& b, const Tensor& out) = 0;
  virtual void do_column_sums(const Tensor& x, const Tensor& out, float alpha, float beta) = 0;
  /// out = sum (a - b)^2, or sum a^2 where b is null.
  virtual void do_sum_squares(const Tensor& a, const Tensor* b, const Tensor& out) = 0;
  virtual void do_uniform(const Tensor& out, RandomDraw draw) = 0;
  virtual void do_bernoulli(const Tensor& prob, const Tensor& out, RandomDraw draw) = 0;
  /// out = mean + stddev * N(0,1), or out += stddev * N(0,1) where accumulate is true.
  virtual void do_gaussian(const Tensor& out, float mean, float stddev, bool accumulate,
                           RandomDraw draw) = 0;
  virtual void do_gather_rows(const Tensor& data, const Tensor& index, const Tensor& out) = 0;
  virtual void do_gather_history(const Tensor& data, const Tensor& index, int order,
                                 const Tensor& out) = 0;

 private:
  friend class Backend;
  friend CRBM_API void reset_counters(Backend& backend);
  friend CRBM_API void record_gemms(Backend& backend, std::vector<GemmCall>* sink);
  Backend* owner_ = nullptr;
  BackendCounters counters_;
  std::vector<GemmCall>* gemm_sink_ = nullptr;
};

}  // namespace crbm
