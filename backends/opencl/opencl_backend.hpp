// The OpenCL backend: one context, one in-order queue, CLBlast for GEMM, crbm's own kernels
// (cl/*.cl) for everything else. Nothing waits for the device except download() and
// synchronize(). One backend is used by one thread at a time.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <string>

#include "cl_common.hpp"
#include "crbm/impl/backend_impl.hpp"
#include "crbm/registry.hpp"
#include "program_cache.hpp"

namespace crbm::opencl {

class OpenclBackend final : public BackendImplementation {
 public:
  /// Runs on the given context, device and in-order queue. The backend retains all three and
  /// releases them when destroyed; it never creates a context of its own here.
  /// `options` set the GEMM choice, the CLBlast tuning and the kernel cache (not the device).
  OpenclBackend(cl_context context, cl_device_id device, cl_command_queue queue,
                const BackendOptions& options = {});
  /// Creates a context and queue on `device`.
  OpenclBackend(cl_device_id device, const BackendOptions& options);
  ~OpenclBackend() override;

  DeviceInfo device() const override;
  void* get_proc_address(const char* name) override;

  cl_context context() const { return context_; }
  cl_device_id device_id() const { return device_; }
  cl_command_queue queue() const { return queue_; }
  /// The cl_mem behind a tensor of this backend (its element offset is tensor.offset()).
  static cl_mem buffer_of(const Tensor& tensor);
  /// A tensor over a host buffer (retained), checked against this context and its size.
  Tensor wrap(cl_mem buffer, std::size_t offset, std::int64_t rows, std::int64_t cols, DType dtype);
  /// Later work waits for these events.
  void wait_for(cl_uint count, const cl_event* events);
  /// An event completing with everything enqueued so far.
  cl_event marker();

 protected:
  std::shared_ptr<Buffer> do_alloc(std::size_t bytes) override;
  void do_upload(const Tensor& dst, const void* src, std::size_t bytes) override;
  void do_download(const Tensor& src, void* dst, std::size_t bytes) override;
  void do_copy(const Tensor& src, const Tensor& dst) override;
  void do_fill(const Tensor& dst, float value) override;
  void do_synchronize() override;
  void do_gemm(Transpose trans_a, Transpose trans_b, std::int64_t m, std::int64_t n, std::int64_t k,
               float alpha, const Tensor& a, const Tensor& b, float beta, const Tensor& c) override;
  void do_axpby(float alpha, const Tensor& x, float beta, const Tensor& y) override;
  void do_hadamard(const Tensor& a, const Tensor& b, const Tensor& out) override;
  void do_add_row_vector(const Tensor& x, const Tensor& row, float alpha) override;
  void do_sigmoid(const Tensor& x, const Tensor* bias, const Tensor& out) override;
  void do_bias_sigmoid_bernoulli(const Tensor& x, const Tensor* bias, const Tensor& prob,
                                 const Tensor& sample, RandomDraw draw) override;
  void do_gibbs_hidden(const Tensor& x, const Tensor* gate, Transpose trans_w, const Tensor& w,
                       const Tensor& bias, const Tensor& prob, const Tensor& sample,
                       RandomDraw draw, const Tensor& out, const Tensor* out_bias,
                       int steps) override;
  void do_softplus(const Tensor& x, const Tensor& out) override;
  void do_momentum_update(const Tensor& value, const Tensor& gradient, const Tensor& increment,
                          float rate, float momentum, float decay) override;
  void do_shift_history(const Tensor& past, const Tensor& frame, const Tensor& out) override;
  void do_transpose(const Tensor& a, const Tensor& out) override;
  void do_row_outer(const Tensor& a, const Tensor& b, const Tensor& out) override;
  void do_row_contract(const Tensor& t, const Tensor& b, const Tensor& out) override;
  void do_column_sums(const Tensor& x, const Tensor& out, float alpha, float beta) override;
  void do_sum_squares(const Tensor& a, const Tensor* b, const Tensor& out) override;
  void do_uniform(const Tensor& out, RandomDraw draw) override;
  void do_bernoulli(const Tensor& prob, const Tensor& out, RandomDraw draw) override;
  void do_gaussian(const Tensor& out, float mean, float stddev, bool accumulate,
                   RandomDraw draw) override;
  void do_gather_rows(const Tensor& data, const Tensor& index, const Tensor& out) override;
  void do_gather_history(const Tensor& data, const Tensor& index, int order,
                         const Tensor& out) override;

 private:
  struct Kernels;
  void init(const BackendOptions& options);
  void build_programs(const BackendOptions& options);
  template <typename... Args>
  void launch(cl_kernel kernel, std::size_t work_items, const Args&... args);
  /// launch() with work-groups of `local` items.
  template <typename... Args>
  void launch_in_groups(cl_kernel kernel, std::size_t work_items, std::size_t local,
                        const Args&... args);
  void gather(const Tensor& data, const Tensor& index, int count, int back, const Tensor& out);

  /// CLBlast's scratch buffer for a GEMM of this shape: made (and grown) here, never inside
  /// CLBlast, whose own allocation failures end the process from a destructor (CLBlast 1.5).
  cl_mem gemm_scratch(const std::array<std::size_t, 12>& shape);

  cl_context context_ = nullptr;
  cl_device_id device_ = nullptr;
  cl_command_queue queue_ = nullptr;
  std::unique_ptr<ProgramCache> programs_;
  std::unique_ptr<Kernels> kernels_;
  std::map<std::array<std::size_t, 12>, std::size_t> gemm_scratch_bytes_;  // by GEMM shape
  cl_mem gemm_scratch_ = nullptr;
  std::size_t local_mem_bytes_ = 0;  // CL_DEVICE_LOCAL_MEM_SIZE
  bool own_gemm_ = false;            // our tiled GEMM kernels instead of CLBlast's (CPU devices)
  std::size_t gemm_scratch_capacity_ = 0;
};

}  // namespace crbm::opencl
