#include "crbm/conditional_rbm.hpp"

#include <cmath>

#include "crbm/error.hpp"

namespace crbm {
namespace {

CrbmConfig checked(const CrbmConfig& c, bool allow_order_zero) {
  const auto bad = [](const std::string& what) { throw InvalidArgument("CRBM: " + what); };
  if (c.visible < 1) bad("visible dimension must be >= 1, got " + std::to_string(c.visible));
  if (c.hidden < 1) bad("hidden units must be >= 1, got " + std::to_string(c.hidden));
  if (c.order < (allow_order_zero ? 0 : 1)) {
    bad("order (frames of history) must be >= 1, got " + std::to_string(c.order));
  }
  if (c.labels < 0) bad("labels must be >= 0, got " + std::to_string(c.labels));
  if (c.gated) {
    if (c.labels < 1) bad("the gated CRBM needs labels >= 1 (its weights are gated by them)");
    const double bytes = 4.0 * double(c.visible) * double(c.labels) * double(c.hidden);
    if (bytes > double(c.max_gated_weight_bytes)) {
      const auto mib = [](double b) {
        return std::to_string(static_cast<long long>(b / (1 << 20))) + " MiB";
      };
      bad("the gated CRBM's three-way weights D x H x L = " + std::to_string(c.visible) + " x " +
          std::to_string(c.hidden) + " x " + std::to_string(c.labels) + " need " + mib(bytes) +
          " (and as much again for gradient and momentum each), above the limit of " +
          mib(double(c.max_gated_weight_bytes)) +
          "; use fewer hidden units, or the FCRBM, whose "
          "factored weights grow as (D + H + L) x F");
    }
  }
  if (!std::isfinite(c.learning_rate) || c.learning_rate < 0) {
    bad("learning rate must be finite and >= 0, got " + std::to_string(c.learning_rate));
  }
  return c;
}

}  // namespace

ConditionalRbm::ConditionalRbm(Backend& backend, const CrbmConfig& config)
    : ConditionalRbm(backend, checked(config, false), Unchecked{}) {}

ConditionalRbm::ConditionalRbm(Backend& backend, const CrbmConfig& config, Unchecked)
    : Model(backend, config.visible, config.hidden, config.order, config.labels,
            config.visible_type),
      config_(checked(config, true)) {
  const std::int64_t d = config.visible, h = config.hidden, nd = config.order * d;
  const float lr = config.learning_rate;
  w_ = add_parameter("W", config.gated ? d * config.labels : d, h, lr, true);
  if (nd > 0) {
    A_ = add_parameter("A", nd, d, lr, true);
    B_ = add_parameter("B", nd, h, lr, true);
  }
  if (config.labels > 0) {
    Lv_ = add_parameter("Lv", config.labels, d, lr, true);
    Lh_ = add_parameter("Lh", config.labels, h, lr, true);
  }
  a_ = add_parameter("a", 1, d, lr, false);
  b_ = add_parameter("b", 1, h, lr, false);
  Rng rng(config.seed, /*stream=*/0);
  init_gaussian(parameters()[w_], 0.0f, 0.01f, rng);
  if (nd > 0) {
    init_gaussian(parameters()[A_], 0.0f, 0.01f, rng);
    init_gaussian(parameters()[B_], 0.0f, 0.01f, rng);
  }
  if (config.labels > 0) {
    init_gaussian(parameters()[Lv_], 0.0f, 0.01f, rng);
    init_gaussian(parameters()[Lh_], 0.0f, 0.01f, rng);
  }
  init_gaussian(parameters()[a_], 0.0f, 0.01f, rng);
  init_gaussian(parameters()[b_], -1.0f, 0.01f, rng);
  ones_h_ = backend.alloc(h, 1);
  ones_d_ = backend.alloc(d, 1);
  backend.fill(ones_h_, 1.0f);
  backend.fill(ones_d_, 1.0f);
}

std::map<std::string, std::string> ConditionalRbm::hyperparameters() const {
  return {{"visible", std::to_string(config_.visible)},
          {"hidden", std::to_string(config_.hidden)},
          {"order", std::to_string(config_.order)},
          {"labels", std::to_string(config_.labels)},
          {"gated", config_.gated ? "1" : "0"},
          {"visible_type", config_.visible_type == VisibleType::kGaussian ? "gaussian" : "binary"},
          {"learning_rate", std::to_string(config_.learning_rate)},
          {"seed", std::to_string(config_.seed)}};
}

void ConditionalRbm::reserve(std::int64_t rows) {
  if (rows <= reserved_rows_) return;
  Backend& be = backend();
  vis_bias_ = be.alloc(rows, visible_dim());
  hid_bias_ = be.alloc(rows, hidden_dim());
  hid_in_ = be.alloc(rows, hidden_dim());
  vis_tmp_ = be.alloc(rows, visible_dim());
  if (config_.gated) {
    outer_ = be.alloc(rows, visible_dim() * label_dim());
    gated_tmp_ = be.alloc(rows, visible_dim() * label_dim());
  }
  reserved_rows_ = rows;
}

void ConditionalRbm::check_rows(const char* op, const Tensor& t) const {
  if (t.rows() != rows_) {
    throw InvalidArgument(std::string("CRBM::") + op + ": " + t.describe() +
                          " does not match the conditioned batch of " + std::to_string(rows_) +
                          " rows (call condition() first)");
  }
}

void ConditionalRbm::condition(const Batch& batch) {
  const std::int64_t r = batch.size();
  if (batch.visible.cols() != visible_dim()) {
    throw InvalidArgument("CRBM::condition: visible is " + batch.visible.describe() +
                          ", the model has " + std::to_string(visible_dim()) + " visible units");
  }
  if (order() > 0 && (batch.past.rows() != r || batch.past.cols() != order() * visible_dim())) {
    throw InvalidArgument("CRBM::condition: past is " + batch.past.describe() + ", need " +
                          std::to_string(r) + "x" + std::to_string(order() * visible_dim()));
  }
  if (label_dim() > 0 && (batch.labels.rows() != r || batch.labels.cols() != label_dim())) {
    throw InvalidArgument("CRBM::condition: labels are " + batch.labels.describe() + ", need " +
                          std::to_string(r) + "x" + std::to_string(label_dim()));
  }
  reserve(r);
  rows_ = r;
  past_ = batch.past;
  labels_ = batch.labels;
  Backend& be = backend();
  const Tensor a_hat = vis_bias_.rows(0, r), b_hat = hid_bias_.rows(0, r);
  if (order() > 0) {
    be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, past_, parameters()[A_].value, 0.0f, a_hat);
    be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, past_, parameters()[B_].value, 0.0f, b_hat);
  } else {
    be.fill(a_hat, 0.0f);
    be.fill(b_hat, 0.0f);
  }
  if (label_dim() > 0) {
    be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, labels_, parameters()[Lv_].value, 1.0f, a_hat);
    be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, labels_, parameters()[Lh_].value, 1.0f, b_hat);
  }
  be.add_row_vector(a_hat, parameters()[a_].value);
  be.add_row_vector(b_hat, parameters()[b_].value);
}

void ConditionalRbm::hidden_input(const Tensor& v, const Tensor& in) {
  Backend& be = backend();
  be.copy(hid_bias_.rows(0, rows_), in);
  if (config_.gated) {
    const Tensor vy = outer_.rows(0, rows_);
    be.row_outer(v, labels_, vy);
    be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, vy, parameters()[w_].value, 1.0f, in);
  } else {
    be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, v, parameters()[w_].value, 1.0f, in);
  }
}

void ConditionalRbm::up(const Tensor& v, const Tensor& prob, const Tensor& sample,
                        RandomDraw draw) {
  check_rows("up", v);
  Backend& be = backend();
  const Tensor in = hid_in_.rows(0, rows_);
  hidden_input(v, in);
  if (sample.empty()) {
    be.sigmoid(in, prob);
  } else {
    be.sigmoid_bernoulli(in, prob, sample, draw);
  }
}

void ConditionalRbm::down(const Tensor& h, const Tensor& mean) {
  check_rows("down", h);
  Backend& be = backend();
  if (config_.gated) {
    // sum_jl W(iL + l, j) h_j y_l: h W^T (R x DL), then contracted with y.
    const Tensor hw = gated_tmp_.rows(0, rows_), tmp = vis_tmp_.rows(0, rows_);
    be.gemm(Transpose::kNo, Transpose::kYes, 1.0f, h, parameters()[w_].value, 0.0f, hw);
    be.row_contract(hw, labels_, tmp);
    be.copy(vis_bias_.rows(0, rows_), mean);
    be.axpby(1.0f, tmp, 1.0f, mean);
  } else {
    be.copy(vis_bias_.rows(0, rows_), mean);
    be.gemm(Transpose::kNo, Transpose::kYes, 1.0f, h, parameters()[w_].value, 1.0f, mean);
  }
  if (visible_type() == VisibleType::kBinary) be.sigmoid(mean, mean);
}

void ConditionalRbm::gibbs_step(const Tensor& v, const Tensor& prob, const Tensor& sample,
                                RandomDraw draw) {
  if (config_.gated) {  // the label gating is a row-wise outer product, not a fused op
    Model::gibbs_step(v, prob, sample, draw);
    return;
  }
  check_rows("gibbs_step", v);
  Backend& be = backend();
  // v = sample W^T + a^: the sums of up() and down() in the same order.
  be.gibbs_hidden(v, Tensor(), Transpose::kNo, parameters()[w_].value, hid_bias_.rows(0, rows_),
                  prob, sample, draw, v, vis_bias_.rows(0, rows_));
  if (visible_type() == VisibleType::kBinary) be.sigmoid(v, v);
}

void ConditionalRbm::gibbs_chain(const Tensor& v, const Tensor& prob, const Tensor& sample,
                                 int steps, Rng& rng) {
  // Gaussian visibles without gating: the whole chain is one op (binary visibles take a sigmoid
  // between the steps, gated ones a row-wise product).
  if (config_.gated || visible_type() == VisibleType::kBinary || steps < 1) {
    Model::gibbs_chain(v, prob, sample, steps, rng);
    return;
  }
  check_rows("gibbs_chain", v);
  backend().gibbs_hidden(v, Tensor(), Transpose::kNo, parameters()[w_].value,
                         hid_bias_.rows(0, rows_), prob, sample, rng.next_run(sample.size(), steps),
                         v, vis_bias_.rows(0, rows_), steps);
}

void ConditionalRbm::statistics(const Tensor& v, const Tensor& h, float scale, bool accumulate) {
  check_rows("statistics", v);
  check_rows("statistics", h);
  Backend& be = backend();
  const float beta = accumulate ? 1.0f : 0.0f;
  auto& ps = parameters();
  if (config_.gated) {
    const Tensor vy = outer_.rows(0, rows_);
    be.row_outer(v, labels_, vy);
    be.gemm(Transpose::kYes, Transpose::kNo, scale, vy, h, beta, ps[w_].gradient);
  } else {
    be.gemm(Transpose::kYes, Transpose::kNo, scale, v, h, beta, ps[w_].gradient);
  }
  if (order() > 0) {
    be.gemm(Transpose::kYes, Transpose::kNo, scale, past_, v, beta, ps[A_].gradient);
    be.gemm(Transpose::kYes, Transpose::kNo, scale, past_, h, beta, ps[B_].gradient);
  }
  if (label_dim() > 0) {
    be.gemm(Transpose::kYes, Transpose::kNo, scale, labels_, v, beta, ps[Lv_].gradient);
    be.gemm(Transpose::kYes, Transpose::kNo, scale, labels_, h, beta, ps[Lh_].gradient);
  }
  // -dE/da = v - a (Gaussian) or v (binary); -dE/db = h.
  be.column_sums(v, ps[a_].gradient, scale, beta);
  if (visible_type() == VisibleType::kGaussian) {
    be.axpby(-scale * static_cast<float>(rows_), ps[a_].value, 1.0f, ps[a_].gradient);
  }
  be.column_sums(h, ps[b_].gradient, scale, beta);
}

void ConditionalRbm::free_energy(const Tensor& v, const Tensor& out) {
  check_rows("free_energy", v);
  if (out.rows() != rows_ || out.cols() != 1) {
    throw InvalidArgument("CRBM::free_energy: out must be " + std::to_string(rows_) + "x1, got " +
                          out.describe());
  }
  Backend& be = backend();
  const Tensor in = hid_in_.rows(0, rows_), tmp = vis_tmp_.rows(0, rows_);
  hidden_input(v, in);
  be.softplus(in, in);
  be.gemm(Transpose::kNo, Transpose::kNo, -1.0f, in, ones_h_, 0.0f, out);  // - sum softplus
  const Tensor& a = parameters()[a_].value;
  if (visible_type() == VisibleType::kGaussian) {
    // + 0.5 |v - a|^2 - v.(a^ - a)
    be.copy(v, tmp);
    be.add_row_vector(tmp, a, -1.0f);
    be.hadamard(tmp, tmp, tmp);
    be.gemm(Transpose::kNo, Transpose::kNo, 0.5f, tmp, ones_d_, 1.0f, out);
    be.copy(vis_bias_.rows(0, rows_), tmp);
    be.add_row_vector(tmp, a, -1.0f);
  } else {
    be.copy(vis_bias_.rows(0, rows_), tmp);  // - v.a^
  }
  be.hadamard(tmp, v, tmp);
  be.gemm(Transpose::kNo, Transpose::kNo, -1.0f, tmp, ones_d_, 1.0f, out);
}

namespace {
CrbmConfig rbm_config(std::int64_t visible, std::int64_t hidden, VisibleType visible_type,
                      float learning_rate, std::uint64_t seed) {
  CrbmConfig c;
  c.visible = visible;
  c.hidden = hidden;
  c.order = 0;
  c.visible_type = visible_type;
  c.learning_rate = learning_rate;
  c.seed = seed;
  return c;
}
}  // namespace

Rbm::Rbm(Backend& backend, std::int64_t visible, std::int64_t hidden, VisibleType visible_type,
         float learning_rate, std::uint64_t seed)
    : ConditionalRbm(backend, rbm_config(visible, hidden, visible_type, learning_rate, seed),
                     Unchecked{}) {}

}  // namespace crbm
