// Backend: argument checks, counters, then the implementation (crbm/impl/backend_impl.hpp);
// and the default fused Gibbs half-sweep of an implementation, as GEMMs and elementwise passes.
#include "crbm/backend.hpp"

#include <cmath>
#include <sstream>
#include <utility>

#include "crbm/error.hpp"
#include "crbm/impl/backend_impl.hpp"
#include "crbm/instrumentation.hpp"

namespace crbm {
namespace {

[[noreturn]] void fail(const char* op, const std::string& what) {
  throw InvalidArgument(std::string("Backend::") + op + ": " + what);
}

void check_dtype(const char* op, const char* role, const Tensor& t, DType want) {
  if (t.dtype() != want) {
    fail(op, std::string(role) + " must be " + dtype_name(want) + ", got " + t.describe());
  }
}

void check_same_shape(const char* op, const char* ra, const Tensor& a, const char* rb,
                      const Tensor& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    fail(op, std::string("shapes differ: ") + ra + " is " + a.describe() + ", " + rb + " is " +
                 b.describe());
  }
}

void check_row_vector(const char* op, const char* role, const Tensor& v, std::int64_t cols) {
  if (v.rows() != 1 || v.cols() != cols) {
    fail(op, std::string(role) + " must be 1x" + std::to_string(cols) + ", got " + v.describe());
  }
}

// Whether two views share any element of one buffer.
bool overlaps(const Tensor& x, const Tensor& y) {
  if (x.buffer() != y.buffer()) return false;
  const auto x0 = x.offset(), x1 = x.offset() + static_cast<std::size_t>(x.size());
  const auto y0 = y.offset(), y1 = y.offset() + static_cast<std::size_t>(y.size());
  return x0 < y1 && y0 < x1;
}

}  // namespace

Backend::Backend(std::string name, std::unique_ptr<BackendImplementation> implementation)
    : name_(std::move(name)), impl_(std::move(implementation)) {
  if (!impl_) throw InvalidArgument("Backend: no implementation");
  impl_->owner_ = this;
}
Backend::~Backend() = default;

DeviceInfo Backend::device() const { return impl_->device(); }
void* Backend::get_proc_address(const char* name) { return impl_->get_proc_address(name); }

BackendImplementation::~BackendImplementation() = default;
void* BackendImplementation::get_proc_address(const char*) { return nullptr; }

const BackendCounters& counters(const Backend& backend) {
  return backend.implementation().counters();
}
void reset_counters(Backend& backend) { backend.implementation().counters_ = BackendCounters{}; }
void record_gemms(Backend& backend, std::vector<GemmCall>* sink) {
  backend.implementation().gemm_sink_ = sink;
}

void Backend::check_f32(
    const char* op, std::initializer_list<std::pair<const char*, const Tensor*>> tensors) const {
  for (const auto& [role, t] : tensors) {
    check_mine(op, *t);
    check_dtype(op, role, *t, DType::kF32);
  }
}

void Backend::check_mine(const char* op, const Tensor& t) const {
  if (t.empty()) fail(op, "empty (unallocated) tensor");
  if (t.backend() != this) {
    fail(op, "a " + t.describe() + " tensor belongs to another backend instance" +
                 " (tensors cannot be mixed between backends; copy through the host)");
  }
}

Tensor Backend::alloc(std::int64_t rows, std::int64_t cols, DType dtype) {
  if (rows < 0 || cols < 0) {
    fail("alloc", "negative shape " + std::to_string(rows) + "x" + std::to_string(cols));
  }
  // Zero-sized tensors still get a (tiny) buffer so views and checks work uniformly.
  const std::size_t bytes = static_cast<std::size_t>(rows * cols) * 4;
  impl_->count_allocation(bytes == 0 ? 4 : bytes);
  return Tensor(impl_->do_alloc(bytes == 0 ? 4 : bytes), 0, rows, cols, dtype);
}

void Backend::transfer(bool to_device, const Tensor& t, DType type, void* host, std::size_t count) {
  const char* op = to_device ? "upload" : "download";
  check_mine(op, t);
  check_dtype(op, to_device ? "dst" : "src", t, type);
  if (count != static_cast<std::size_t>(t.size())) {
    fail(op, std::to_string(count) + (type == DType::kF32 ? " values" : " indices") + " for a " +
                 t.describe() + " tensor");
  }
  if (to_device) {
    ++impl_->counters_.uploads;
    impl_->counters_.upload_bytes += count * 4;
    if (count) impl_->do_upload(t, host, count * 4);
  } else {
    ++impl_->counters_.downloads;
    ++impl_->counters_.waits;
    impl_->counters_.download_bytes += count * 4;
    if (count) impl_->do_download(t, host, count * 4);
  }
}

void Backend::upload(const Tensor& dst, const float* src, std::size_t count) {
  transfer(true, dst, DType::kF32, const_cast<float*>(src), count);
}

void Backend::upload(const Tensor& dst, const std::int32_t* src, std::size_t count) {
  transfer(true, dst, DType::kI32, const_cast<std::int32_t*>(src), count);
}

void Backend::download(const Tensor& src, float* dst, std::size_t count) {
  transfer(false, src, DType::kF32, dst, count);
}

void Backend::download(const Tensor& src, std::int32_t* dst, std::size_t count) {
  transfer(false, src, DType::kI32, dst, count);
}

std::vector<float> Backend::download(const Tensor& src) {
  std::vector<float> out(static_cast<std::size_t>(src.size()));
  download(src, out.data(), out.size());
  return out;
}

void Backend::copy(const Tensor& src, const Tensor& dst) {
  check_mine("copy", src);
  check_mine("copy", dst);
  check_same_shape("copy", "src", src, "dst", dst);
  if (src.dtype() != dst.dtype()) {
    fail("copy", "element types differ: " + src.describe() + " -> " + dst.describe());
  }
  ++impl_->counters_.ops;
  if (src.size()) impl_->do_copy(src, dst);
}

void Backend::fill(const Tensor& dst, float value) {
  check_f32("fill", {{"dst", &dst}});
  ++impl_->counters_.ops;
  if (dst.size()) impl_->do_fill(dst, value);
}

void Backend::synchronize() {
  ++impl_->counters_.waits;
  impl_->do_synchronize();
}

void Backend::gemm(Transpose trans_a, Transpose trans_b, float alpha, const Tensor& a,
                   const Tensor& b, float beta, const Tensor& c) {
  check_f32("gemm", {{"A", &a}, {"B", &b}, {"C", &c}});
  const bool ta = trans_a == Transpose::kYes;
  const bool tb = trans_b == Transpose::kYes;
  const std::int64_t m = ta ? a.cols() : a.rows();
  const std::int64_t k = ta ? a.rows() : a.cols();
  const std::int64_t kb = tb ? b.cols() : b.rows();
  const std::int64_t n = tb ? b.rows() : b.cols();
  if (k != kb || c.rows() != m || c.cols() != n) {
    std::ostringstream msg;
    msg << "shapes do not match: op(A) = " << m << "x" << k << (ta ? " (A^T of " : " (A ")
        << a.describe() << "), op(B) = " << kb << "x" << n << (tb ? " (B^T of " : " (B ")
        << b.describe() << "), C = " << c.describe() << "; need op(A) m x k, op(B) k x n, C m x n";
    fail("gemm", msg.str());
  }
  // Views of one buffer may overlap; refuse rather than compute garbage.
  if (overlaps(a, c) || overlaps(b, c)) fail("gemm", "C overlaps A or B");
  ++impl_->counters_.ops;
  impl_->counters_.gemm_flops += static_cast<std::uint64_t>(2 * m * n * k);
  if (impl_->gemm_sink_) impl_->gemm_sink_->push_back({trans_a, trans_b, m, n, k, beta});
  if (m == 0 || n == 0) return;
  impl_->do_gemm(trans_a, trans_b, m, n, k, alpha, a, b, beta, c);
}

void Backend::gemm_groups(const std::vector<std::int64_t>& starts, const Tensor& a,
                          const std::vector<Tensor>& b, float beta, const Tensor& c) {
  const char* op = "gemm_groups";
  check_f32(op, {{"A", &a}, {"C", &c}});
  if (b.empty() || starts.size() != b.size()) {
    fail(op, "need one start per B and at least one group; got " + std::to_string(starts.size()) +
                 " starts for " + std::to_string(b.size()) + " B");
  }
  const std::int64_t m = a.rows(), k = a.cols(), n = c.cols();
  if (c.rows() != m) fail(op, "C must have A's rows: A " + a.describe() + ", C " + c.describe());
  for (std::size_t g = 0; g < b.size(); ++g) {
    check_f32(op, {{"B", &b[g]}});
    if (b[g].rows() != k || b[g].cols() != n) {
      fail(op, "B[" + std::to_string(g) + "] is " + b[g].describe() + ", need " +
                   std::to_string(k) + "x" + std::to_string(n));
    }
    if ((g == 0 && starts[g] != 0) || (g > 0 && starts[g] <= starts[g - 1]) || starts[g] >= m) {
      fail(op, "starts must begin at 0 and ascend within A's " + std::to_string(m) + " rows");
    }
    if (overlaps(b[g], c)) fail(op, "C overlaps a B");
  }
  if (overlaps(a, c)) fail(op, "C overlaps A");
  ++impl_->counters_.ops;
  impl_->counters_.gemm_flops += static_cast<std::uint64_t>(2 * m * n * k);
  if (impl_->gemm_sink_)
    impl_->gemm_sink_->push_back({Transpose::kNo, Transpose::kNo, m, n, k, beta});
  if (n == 0) return;
  impl_->do_gemm_groups(starts, a, b, beta, c);
}

void BackendImplementation::do_gemm_groups(const std::vector<std::int64_t>& starts, const Tensor& a,
                                           const std::vector<Tensor>& b, float beta,
                                           const Tensor& c) {
  for (std::size_t g = 0; g < b.size(); ++g) {
    const std::int64_t r0 = starts[g], r1 = g + 1 < b.size() ? starts[g + 1] : a.rows();
    do_gemm(Transpose::kNo, Transpose::kNo, r1 - r0, c.cols(), a.cols(), 1.0f, a.rows(r0, r1 - r0),
            b[g], beta, c.rows(r0, r1 - r0));
  }
}

void Backend::axpby(float alpha, const Tensor& x, float beta, const Tensor& y) {
  check_f32("axpby", {{"x", &x}, {"y", &y}});
  check_same_shape("axpby", "x", x, "y", y);
  ++impl_->counters_.ops;
  if (y.size()) impl_->do_axpby(alpha, x, beta, y);
}

void Backend::hadamard(const Tensor& a, const Tensor& b, const Tensor& out) {
  check_f32("hadamard", {{"a", &a}, {"b", &b}, {"out", &out}});
  check_same_shape("hadamard", "a", a, "b", b);
  check_same_shape("hadamard", "a", a, "out", out);
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_hadamard(a, b, out);
}

void Backend::scale(const Tensor& x, float alpha) {
  check_f32("scale", {{"x", &x}});
  ++impl_->counters_.ops;
  if (x.size()) impl_->do_axpby(0.0f, x, alpha, x);
}

void Backend::add_row_vector(const Tensor& x, const Tensor& row, float alpha) {
  check_f32("add_row_vector", {{"x", &x}, {"row", &row}});
  check_row_vector("add_row_vector", "row", row, x.cols());
  ++impl_->counters_.ops;
  if (x.size()) impl_->do_add_row_vector(x, row, alpha);
}

void Backend::sigmoid(const Tensor& x, const Tensor& out) {
  check_f32("sigmoid", {{"x", &x}, {"out", &out}});
  check_same_shape("sigmoid", "x", x, "out", out);
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_sigmoid(x, nullptr, out);
}

void Backend::bias_sigmoid(const Tensor& x, const Tensor& bias, const Tensor& out) {
  check_f32("bias_sigmoid", {{"x", &x}, {"bias", &bias}, {"out", &out}});
  check_same_shape("bias_sigmoid", "x", x, "out", out);
  check_row_vector("bias_sigmoid", "bias", bias, x.cols());
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_sigmoid(x, &bias, out);
}

void Backend::bias_sigmoid_bernoulli(const Tensor& x, const Tensor& bias, const Tensor& prob,
                                     const Tensor& sample, RandomDraw draw) {
  const char* op = "bias_sigmoid_bernoulli";
  check_f32(op, {{"x", &x}, {"bias", &bias}, {"prob", &prob}, {"sample", &sample}});
  check_same_shape(op, "x", x, "prob", prob);
  check_same_shape(op, "x", x, "sample", sample);
  check_row_vector(op, "bias", bias, x.cols());
  ++impl_->counters_.ops;
  if (x.size()) impl_->do_bias_sigmoid_bernoulli(x, &bias, prob, sample, draw);
}

void Backend::sigmoid_bernoulli(const Tensor& x, const Tensor& prob, const Tensor& sample,
                                RandomDraw draw) {
  const char* op = "sigmoid_bernoulli";
  check_f32(op, {{"x", &x}, {"prob", &prob}, {"sample", &sample}});
  check_same_shape(op, "x", x, "prob", prob);
  check_same_shape(op, "x", x, "sample", sample);
  ++impl_->counters_.ops;
  if (x.size()) impl_->do_bias_sigmoid_bernoulli(x, nullptr, prob, sample, draw);
}

void Backend::gibbs_hidden(const Tensor& x, const Tensor& gate, Transpose trans_w, const Tensor& w,
                           const Tensor& bias, const Tensor& prob, const Tensor& sample,
                           RandomDraw draw, const Tensor& out, const Tensor& out_bias, int steps) {
  const char* op = "gibbs_hidden";
  check_f32(
      op,
      {{"x", &x}, {"W", &w}, {"bias", &bias}, {"prob", &prob}, {"sample", &sample}, {"out", &out}});
  if (!gate.empty()) check_f32(op, {{"gate", &gate}});
  if (!out_bias.empty()) check_f32(op, {{"out_bias", &out_bias}});
  const bool hidden_major = trans_w == Transpose::kYes;
  const std::int64_t rows = x.rows(), f = x.cols(), h = bias.cols();
  const std::int64_t w_rows = hidden_major ? h : f, w_cols = hidden_major ? f : h;
  if (w.rows() != w_rows || w.cols() != w_cols || bias.rows() != rows) {
    fail(op, "need x R x F, bias R x H and W " + std::string(hidden_major ? "H x F" : "F x H") +
                 "; got x " + x.describe() + ", bias " + bias.describe() + ", W " + w.describe());
  }
  check_same_shape(op, "bias", bias, "prob", prob);
  check_same_shape(op, "bias", bias, "sample", sample);
  check_same_shape(op, "x", x, "out", out);
  if (!gate.empty()) check_same_shape(op, "x", x, "gate", gate);
  if (!out_bias.empty()) check_same_shape(op, "x", x, "out_bias", out_bias);
  for (const Tensor* result : {&prob, &sample}) {
    for (const Tensor* input :
         {&x, &w, &bias, &out, &gate, &out_bias, result == &prob ? &sample : &prob}) {
      if (!input->empty() && overlaps(*result, *input)) {
        fail(op, "prob and sample may not overlap each other, x, W, bias, gate, out or out_bias");
      }
    }
  }
  if (overlaps(out, w) || overlaps(out, bias) || (!gate.empty() && overlaps(out, gate)) ||
      (!out_bias.empty() && overlaps(out, out_bias))) {
    fail(op, "out may alias x but not W, bias, gate or out_bias");
  }
  if (overlaps(out, x) && out.offset() != x.offset())
    fail(op, "out must be x itself or not overlap it");
  if (steps < 1) fail(op, "steps must be >= 1, got " + std::to_string(steps));
  if (steps > 1 && !(out.buffer() == x.buffer() && out.offset() == x.offset())) {
    fail(op, "with steps > 1 the sweep repeats in place: out must be x");
  }
  ++impl_->counters_.ops;
  impl_->counters_.gemm_flops +=
      static_cast<std::uint64_t>(steps) * static_cast<std::uint64_t>(4 * rows * h * f);
  for (int s = 0; impl_->gemm_sink_ && s < steps; ++s) {
    impl_->gemm_sink_->push_back({Transpose::kNo, trans_w, rows, h, f, 1.0f});
    impl_->gemm_sink_->push_back(
        {Transpose::kNo, hidden_major ? Transpose::kNo : Transpose::kYes, rows, f, h, 0.0f});
  }
  if (rows == 0 || h == 0 || f == 0) {
    // No rows, no hiddens or no inputs: the GEMM path's rules (empty sums are 0); every step
    // gives the same out, and prob and sample from the last step's draw.
    if (out.size()) {
      if (out_bias.empty())
        impl_->do_fill(out, 0.0f);
      else
        impl_->do_copy(out_bias, out);
    }
    if (prob.size()) {
      impl_->do_copy(bias, prob);
      impl_->do_bias_sigmoid_bernoulli(prob, nullptr, prob, sample,
                                       draw_after(draw, rows * h, steps - 1));
    }
    return;
  }
  impl_->do_gibbs_hidden(x, gate.empty() ? nullptr : &gate, trans_w, w, bias, prob, sample, draw,
                         out, out_bias.empty() ? nullptr : &out_bias, steps);
}

void Backend::softplus(const Tensor& x, const Tensor& out) {
  check_f32("softplus", {{"x", &x}, {"out", &out}});
  check_same_shape("softplus", "x", x, "out", out);
  ++impl_->counters_.ops;
  if (x.size()) impl_->do_softplus(x, out);
}

void Backend::momentum_update(const Tensor& value, const Tensor& gradient, const Tensor& increment,
                              float rate, float momentum, float decay) {
  const char* op = "momentum_update";
  check_f32(op, {{"value", &value}, {"gradient", &gradient}, {"increment", &increment}});
  check_same_shape(op, "value", value, "gradient", gradient);
  check_same_shape(op, "value", value, "increment", increment);
  if (!std::isfinite(rate) || !std::isfinite(momentum) || !std::isfinite(decay)) {
    fail(op, "rate, momentum and decay must be finite");
  }
  ++impl_->counters_.ops;
  if (value.size()) impl_->do_momentum_update(value, gradient, increment, rate, momentum, decay);
}

void Backend::transpose(const Tensor& a, const Tensor& out) {
  const char* op = "transpose";
  check_f32(op, {{"a", &a}, {"out", &out}});
  if (out.rows() != a.cols() || out.cols() != a.rows()) {
    fail(op, "out must be " + std::to_string(a.cols()) + "x" + std::to_string(a.rows()) +
                 " for a " + a.describe() + ", got " + out.describe());
  }
  if (overlaps(a, out)) fail(op, "out overlaps a");
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_transpose(a, out);
}

void Backend::shift_history(const Tensor& past, const Tensor& frame, const Tensor& out) {
  const char* op = "shift_history";
  check_f32(op, {{"past", &past}, {"frame", &frame}, {"out", &out}});
  check_same_shape(op, "past", past, "out", out);
  if (frame.rows() != past.rows() || frame.cols() == 0 || past.cols() % frame.cols() != 0) {
    fail(op, "need frame rows == past rows and past.cols() a multiple of frame.cols(); got past " +
                 past.describe() + ", frame " + frame.describe());
  }
  if (out.buffer() == past.buffer() && out.offset() < past.offset() + past.size() &&
      past.offset() < out.offset() + out.size()) {
    fail(op, "out overlaps past");
  }
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_shift_history(past, frame, out);
}

void Backend::row_outer(const Tensor& a, const Tensor& b, const Tensor& out) {
  const char* op = "row_outer";
  check_f32(op, {{"a", &a}, {"b", &b}, {"out", &out}});
  if (b.rows() != a.rows() || out.rows() != a.rows() || out.cols() != a.cols() * b.cols()) {
    fail(op, "need a R x n, b R x m, out R x (n * m); got a " + a.describe() + ", b " +
                 b.describe() + ", out " + out.describe());
  }
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_row_outer(a, b, out);
}

void Backend::row_contract(const Tensor& t, const Tensor& b, const Tensor& out) {
  const char* op = "row_contract";
  check_f32(op, {{"t", &t}, {"b", &b}, {"out", &out}});
  if (b.rows() != t.rows() || out.rows() != t.rows() || t.cols() != out.cols() * b.cols()) {
    fail(op, "need t R x (n * m), b R x m, out R x n; got t " + t.describe() + ", b " +
                 b.describe() + ", out " + out.describe());
  }
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_row_contract(t, b, out);
}

void Backend::column_sums(const Tensor& x, const Tensor& out, float alpha, float beta) {
  check_f32("column_sums", {{"x", &x}, {"out", &out}});
  check_row_vector("column_sums", "out", out, x.cols());
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_column_sums(x, out, alpha, beta);
}

void Backend::sum_squares(const Tensor& x, const Tensor& out) {
  check_f32("sum_squares", {{"x", &x}, {"out", &out}});
  check_row_vector("sum_squares", "out", out, 1);
  ++impl_->counters_.ops;
  impl_->do_sum_squares(x, nullptr, out);
}

void Backend::squared_distance(const Tensor& a, const Tensor& b, const Tensor& out) {
  check_f32("squared_distance", {{"a", &a}, {"b", &b}, {"out", &out}});
  check_same_shape("squared_distance", "a", a, "b", b);
  check_row_vector("squared_distance", "out", out, 1);
  ++impl_->counters_.ops;
  impl_->do_sum_squares(a, &b, out);
}

void Backend::uniform(const Tensor& out, RandomDraw draw) {
  check_f32("uniform", {{"out", &out}});
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_uniform(out, draw);
}

void Backend::bernoulli(const Tensor& prob, const Tensor& out, RandomDraw draw) {
  check_f32("bernoulli", {{"prob", &prob}, {"out", &out}});
  check_same_shape("bernoulli", "prob", prob, "out", out);
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_bernoulli(prob, out, draw);
}

void Backend::gaussian(const Tensor& out, float mean, float stddev, RandomDraw draw) {
  check_f32("gaussian", {{"out", &out}});
  if (!std::isfinite(mean) || !std::isfinite(stddev) || stddev < 0) {
    fail("gaussian", "mean and stddev must be finite and stddev >= 0");
  }
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_gaussian(out, mean, stddev, false, draw);
}

void Backend::add_gaussian(const Tensor& x, float stddev, RandomDraw draw) {
  check_f32("add_gaussian", {{"x", &x}});
  if (!std::isfinite(stddev) || stddev < 0) fail("add_gaussian", "stddev must be finite, >= 0");
  ++impl_->counters_.ops;
  if (x.size()) impl_->do_gaussian(x, 0.0f, stddev, true, draw);
}

void Backend::gather_rows(const Tensor& data, const Tensor& index, const Tensor& out) {
  check_mine("gather_rows", index);
  check_f32("gather_rows", {{"data", &data}, {"out", &out}});
  check_dtype("gather_rows", "index", index, DType::kI32);
  if (index.size() != out.rows() || out.cols() != data.cols()) {
    fail("gather_rows",
         "need index with out.rows() elements and out.cols() == data.cols(); got data " +
             data.describe() + ", index " + index.describe() + ", out " + out.describe());
  }
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_gather_rows(data, index, out);
}

void Backend::gather_history(const Tensor& data, const Tensor& index, int order,
                             const Tensor& out) {
  check_mine("gather_history", index);
  check_f32("gather_history", {{"data", &data}, {"out", &out}});
  check_dtype("gather_history", "index", index, DType::kI32);
  if (order < 1) fail("gather_history", "order must be >= 1, got " + std::to_string(order));
  if (index.size() != out.rows() || out.cols() != order * data.cols()) {
    fail("gather_history", "need index with out.rows() elements and out.cols() == order * " +
                               std::string("data.cols(); got data ") + data.describe() +
                               ", order " + std::to_string(order) + ", index " + index.describe() +
                               ", out " + out.describe());
  }
  ++impl_->counters_.ops;
  if (out.size()) impl_->do_gather_history(data, index, order, out);
}

void BackendImplementation::do_gibbs_hidden(const Tensor& x, const Tensor* gate, Transpose trans_w,
                                            const Tensor& w, const Tensor& bias, const Tensor& prob,
                                            const Tensor& sample, RandomDraw draw,
                                            const Tensor& out, const Tensor* out_bias, int steps) {
  const std::int64_t rows = x.rows(), f = x.cols(), h = bias.cols();
  const Transpose back = trans_w == Transpose::kYes ? Transpose::kNo : Transpose::kYes;
  for (int s = 0; s < steps; ++s) {  // with steps > 1, out is x
    const Tensor* input = &x;
    if (gate) {  // out holds x .* gate until the second product overwrites it
      do_hadamard(x, *gate, out);
      input = &out;
    }
    do_copy(bias, prob);
    do_gemm(Transpose::kNo, trans_w, rows, h, f, 1.0f, *input, w, 1.0f, prob);
    do_bias_sigmoid_bernoulli(prob, nullptr, prob, sample, draw);
    do_gemm(Transpose::kNo, back, rows, f, h, 1.0f, sample, w, 0.0f, out);
    if (gate) do_hadamard(out, *gate, out);
    if (out_bias) do_axpby(1.0f, *out_bias, 1.0f, out);
    draw = draw_after(draw, rows * h, 1);
  }
}

}  // namespace crbm
