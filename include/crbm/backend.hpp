// Backend: one compute device with one in-order queue, and the operations the models need.
//
// Every method checks shapes, element types and that every tensor belongs to this backend
// (throwing crbm::InvalidArgument with the shapes), counts the call (crbm/instrumentation.hpp),
// and then calls the backend's implementation (crbm/impl/backend_impl.hpp: what a backend
// implementer writes; users never see it). Operations are enqueued in order; only download()
// and synchronize() wait for the device. Users get backends from the registry
// (crbm/registry.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/rng.hpp"
#include "crbm/tensor.hpp"

namespace crbm {

/// Whether a GEMM operand is used as stored or transposed.
enum class Transpose { kNo, kYes };

/// What a registry knows about one device, without creating a context for it.
struct DeviceInfo {
  std::string backend;   ///< "cpu", "opencl"
  int index = 0;         ///< position in the backend's device list
  std::string name;      ///< device name, e.g. "pthread-skylake-avx512-AMD EPYC"
  std::string platform;  ///< OpenCL platform name; "host" for the CPU backend
  std::string kind;      ///< "CPU", "GPU", "ACCELERATOR", ...
  std::string version;   ///< driver / library versions
  int compute_units = 0;
  std::uint64_t memory_bytes = 0;
};

class BackendImplementation;  // crbm/impl/backend_impl.hpp

class CRBM_API Backend final {
 public:
  /// A backend named `name` ("cpu", "opencl") around an implementation: what the registry and
  /// backend plugins make.
  Backend(std::string name, std::unique_ptr<BackendImplementation> implementation);
  ~Backend();
  Backend(const Backend&) = delete;
  Backend& operator=(const Backend&) = delete;

  /// Backend name: "cpu" or "opencl".
  const std::string& name() const { return name_; }
  /// The device this backend runs on.
  DeviceInfo device() const;

  // ---- memory ----------------------------------------------------------------------------------
  /// A new rows x cols tensor; contents undefined until written.
  Tensor alloc(std::int64_t rows, std::int64_t cols, DType dtype = DType::kF32);
  /// Copies count = dst.size() host values into dst (f32 tensor).
  void upload(const Tensor& dst, const float* src, std::size_t count);
  /// Copies count = dst.size() host indices into dst (i32 tensor).
  void upload(const Tensor& dst, const std::int32_t* src, std::size_t count);
  /// Waits for all queued work, then copies src (f32) into count = src.size() host values.
  void download(const Tensor& src, float* dst, std::size_t count);
  /// Waits for all queued work, then copies src (i32) into count = src.size() host values.
  void download(const Tensor& src, std::int32_t* dst, std::size_t count);
  /// Convenience: download into a new vector.
  std::vector<float> download(const Tensor& src);
  /// dst = src (same shape and type; may not overlap).
  void copy(const Tensor& src, const Tensor& dst);
  /// dst(i, j) = value.
  void fill(const Tensor& dst, float value);
  /// Waits until every queued operation has finished.
  void synchronize();

  // ---- matrix products
  // ---------------------------------------------------------------------------
  /// C = alpha * op(A) * op(B) + beta * C, op(X) = X or X^T. op(A) is m x k, op(B) k x n,
  /// C m x n. With beta = 0, C's previous contents are ignored (NaN included).
  void gemm(Transpose trans_a, Transpose trans_b, float alpha, const Tensor& a, const Tensor& b,
            float beta, const Tensor& c);

  /// One product whose row groups each have their own B: for group g, rows [starts[g],
  /// starts[g + 1]) of A and C (the last group up to A's last row),
  ///   C_g = A_g B_g + beta C_g
  /// with A M x K, every B_g K x N and C M x N (op(A) = A, op(B) = B). starts ascends from 0,
  /// one entry per B. C's rows split over a backend's threads as one M-row product's would,
  /// whatever the groups: a batch ordered by label, multiplied by per-label weights (the FCRBM's
  /// collapsed chain). Counted in gemm_flops and record_gemms as one M x N x K product.
  void gemm_groups(const std::vector<std::int64_t>& starts, const Tensor& a,
                   const std::vector<Tensor>& b, float beta, const Tensor& c);

  // ---- elementwise and broadcasts --------------------------------------------------------------
  /// y = alpha * x + beta * y.
  void axpby(float alpha, const Tensor& x, float beta, const Tensor& y);
  /// out = a .* b (elementwise product; out may alias a or b).
  void hadamard(const Tensor& a, const Tensor& b, const Tensor& out);
  /// x = alpha * x.
  void scale(const Tensor& x, float alpha);
  /// x(i, j) += alpha * row(0, j) for every row i; row is 1 x cols.
  void add_row_vector(const Tensor& x, const Tensor& row, float alpha = 1.0f);
  /// out = sigma(x) = 1 / (1 + exp(-x)) (out may alias x).
  void sigmoid(const Tensor& x, const Tensor& out);
  /// out(i, j) = sigma(x(i, j) + bias(0, j)): the hidden probabilities in one pass.
  void bias_sigmoid(const Tensor& x, const Tensor& bias, const Tensor& out);
  /// prob = sigma(x + bias) and sample = (u < prob) with u the uniform draw `draw`: bias,
  /// sigmoid and Bernoulli sampling fused in one pass. prob may alias x.
  void bias_sigmoid_bernoulli(const Tensor& x, const Tensor& bias, const Tensor& prob,
                              const Tensor& sample, RandomDraw draw);

  /// prob = sigma(x) and sample = (u < prob): sampling from precomputed inputs (dynamic biases
  /// already added). prob may alias x.
  void sigmoid_bernoulli(const Tensor& x, const Tensor& prob, const Tensor& sample,
                         RandomDraw draw);
  /// One Gibbs half-sweep through a layer of binary hiddens, fused (the inner loop of generation):
  ///   prob = sigma(bias + (x .* gate) op(W)),  sample = (u < prob),
  ///   out = (sample op(W)^T) .* gate + out_bias
  /// with op(W) = W^T for trans_w = kYes (W stored H x F: a factored model's hidden weights) and
  /// op(W) = W for kNo (W stored F x H: a CRBM's weights). x and out are R x F; bias, prob and
  /// sample R x H; gate and out_bias R x F, or empty for none. out may be x itself (not a part
  /// of it); prob and sample may not alias any input, nor out_bias the output. The draw's
  /// element (r, j) is r * H + j, as in sigmoid_bernoulli. With steps > 1 the sweep repeats in
  /// place (out must be x): step s reads the draw `steps` consecutive Rng::next(R * H) calls give
  /// (offset + s * ceil(R H / 4) blocks; see Rng::next_run), and prob and sample end as the last
  /// step left them. Backends run a few rows in one launch (all steps, the rows in fast memory)
  /// and many as two GEMMs a step; either way each step counts as those two products in
  /// gemm_flops and record_gemms.
  void gibbs_hidden(const Tensor& x, const Tensor& gate, Transpose trans_w, const Tensor& w,
                    const Tensor& bias, const Tensor& prob, const Tensor& sample, RandomDraw draw,
                    const Tensor& out, const Tensor& out_bias = Tensor(), int steps = 1);
  /// out = log(1 + exp(x)) computed without overflow (free energies; out may alias x).
  void softplus(const Tensor& x, const Tensor& out);
  /// The learning step for one parameter, fused:
  ///   increment = momentum * increment + rate * (gradient - decay * value);  value += increment.
  void momentum_update(const Tensor& value, const Tensor& gradient, const Tensor& increment,
                       float rate, float momentum, float decay);
  /// out = a^T: a is R x C, out C x R, and out must not overlap a. For weights a model reads as
  /// op(B) = B^T many times between two updates: a stored transpose turns those products into
  /// op(B) = B ones, which some kernels run faster (the CPU backend's libxsmm).
  void transpose(const Tensor& a, const Tensor& out);
  /// Shifts a history window by one frame: out(i, :) = [past(i, D:), frame(i, :)], D =
  /// frame.cols(), so the oldest frame drops out. out must not alias past.
  void shift_history(const Tensor& past, const Tensor& frame, const Tensor& out);

  /// Row-wise outer products: out(r, i * m + k) = a(r, i) * b(r, k), with a R x n, b R x m and
  /// out R x (n * m) (the inputs of three-way interactions, e.g. v (x) y of a gated CRBM).
  void row_outer(const Tensor& a, const Tensor& b, const Tensor& out);
  /// Row-wise contraction, the adjoint of row_outer: out(r, i) = sum_k t(r, i * m + k) * b(r, k),
  /// with t R x (n * m), b R x m and out R x n.
  void row_contract(const Tensor& t, const Tensor& b, const Tensor& out);

  // ---- reductions ------------------------------------------------------------------------------
  /// out(0, j) = alpha * sum_i x(i, j) + beta * out(0, j); out is 1 x cols (bias gradients).
  void column_sums(const Tensor& x, const Tensor& out, float alpha = 1.0f, float beta = 0.0f);
  /// out(0, 0) = sum_ij x(i, j)^2; out is 1 x 1 and stays on the device.
  void sum_squares(const Tensor& x, const Tensor& out);
  /// out(0, 0) = sum_ij (a(i, j) - b(i, j))^2 (reconstruction error); out is 1 x 1.
  void squared_distance(const Tensor& a, const Tensor& b, const Tensor& out);

  // ---- random sampling (identical bits on every backend; see crbm/rng.hpp)
  // -----------------------
  /// out = uniform [0, 1) draws.
  void uniform(const Tensor& out, RandomDraw draw);
  /// out = (u < prob) ? 1 : 0 with u the uniform draw.
  void bernoulli(const Tensor& prob, const Tensor& out, RandomDraw draw);
  /// out = mean + stddev * N(0, 1) draws (Box-Muller).
  void gaussian(const Tensor& out, float mean, float stddev, RandomDraw draw);
  /// x += stddev * N(0, 1) draws (noise on the past, generation jitter).
  void add_gaussian(const Tensor& x, float stddev, RandomDraw draw);

  // ---- gathering from a device-resident dataset
  // --------------------------------------------------
  /// out(i, :) = data(index(i), :); index is an i32 tensor of size out.rows().
  void gather_rows(const Tensor& data, const Tensor& index, const Tensor& out);
  /// The history window of frame index(i): out(i, k*D:(k+1)*D) = data(index(i) - order + k, :),
  /// k = 0..order-1, oldest first, D = data.cols(); out is rows x (order * D). Every index must
  /// satisfy order <= index(i) < data.rows() (the caller chooses frames with a full history).
  void gather_history(const Tensor& data, const Tensor& index, int order, const Tensor& out);

  /// A backend-specific extra by name (e.g. "crbm_opencl_queue"), or nullptr.
  void* get_proc_address(const char* name);
  /// The implementation (for backend implementers and instrumentation).
  BackendImplementation& implementation() const { return *impl_; }

 private:
  void check_mine(const char* op, const Tensor& t) const;
  /// check_mine and a float32 check for each (role, tensor).
  void check_f32(const char* op,
                 std::initializer_list<std::pair<const char*, const Tensor*>> tensors) const;
  /// The checks and counters of upload (to_device) and download; host is only read on upload.
  void transfer(bool to_device, const Tensor& t, DType type, void* host, std::size_t count);
  std::string name_;
  std::unique_ptr<BackendImplementation> impl_;
};

}  // namespace crbm
