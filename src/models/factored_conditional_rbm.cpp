#include "crbm/factored_conditional_rbm.hpp"

#include <algorithm>
#include <cmath>

#include "crbm/error.hpp"

namespace crbm {

const char* sharing_name(FactorSharing sharing) {
  switch (sharing) {
    case FactorSharing::kNone:
      return "none";
    case FactorSharing::kStyle:
      return "style";
    case FactorSharing::kStylePast:
      return "style-past";
    case FactorSharing::kStylePastVisible:
      return "style-past-visible";
    case FactorSharing::kFull:
      return "full";
  }
  return "?";
}

FactorSharing parse_sharing(const std::string& name) {
  for (auto s : {FactorSharing::kNone, FactorSharing::kStyle, FactorSharing::kStylePast,
                 FactorSharing::kStylePastVisible, FactorSharing::kFull}) {
    if (name == sharing_name(s)) return s;
  }
  throw InvalidArgument("unknown factor sharing '" + name +
                        "'; valid choices: none, style, style-past, style-past-visible, full");
}

const char* chain_path_name(ChainPath path) {
  switch (path) {
    case ChainPath::kAuto:
      return "auto";
    case ChainPath::kFactored:
      return "factored";
    case ChainPath::kCollapsed:
      return "collapsed";
  }
  return "?";
}

ChainPath parse_chain_path(const std::string& name) {
  for (ChainPath p : {ChainPath::kAuto, ChainPath::kFactored, ChainPath::kCollapsed}) {
    if (name == chain_path_name(p)) return p;
  }
  throw InvalidArgument("unknown chain path '" + name +
                        "'; valid choices: auto, factored, collapsed");
}

namespace {

// From this many rows, condition() stores the transposes of the weights read as W^T: at the
// reference size they cost ~0.29 M element moves per condition() and each up() then saves about
// half of its F x H product's time on the CPU backend (docs/performance.md, training speed round
// 2); below it (one generated stream, a few) the products are too small to pay for them.
constexpr std::int64_t kTransposedRows = 16;

void validate(const FcrbmConfig& c) {
  const auto bad = [](const std::string& what) { throw InvalidArgument("FCRBM: " + what); };
  const auto positive = [&](const char* what, std::int64_t v) {
    if (v < 1) bad(std::string(what) + " must be >= 1, got " + std::to_string(v));
  };
  positive("visible dimension", c.visible);
  positive("hidden units", c.hidden);
  positive("order (frames of history)", c.order);
  if (c.labels < 0)
    bad("label count must be >= 0 (0: the factored CRBM, no style), got " +
        std::to_string(c.labels));
  positive("style features", c.style_features);
  for (auto f : c.factors) positive("factor count", f);
  const bool s = c.sharing != FactorSharing::kNone;
  const bool f01 = c.factors[0] == c.factors[1], f02 = c.factors[0] == c.factors[2];
  const bool f12 = c.factors[1] == c.factors[2];
  if (s && !(f01 && f02)) bad("shared style weights need equal factor counts in all three groups");
  if (c.sharing >= FactorSharing::kStylePast && !f12) bad("shared past weights need equal factors");
  for (float r : {c.fast_rate, c.slow_rate}) {
    if (!std::isfinite(r) || r < 0) bad("learning rates must be finite and >= 0");
  }
  if (!std::isfinite(c.init_scale) || c.init_scale < 0) bad("init scale must be finite and >= 0");
}

}  // namespace

FactoredConditionalRbm::FactoredConditionalRbm(Backend& backend, const FcrbmConfig& config)
    : Model(backend, config.visible, config.hidden, config.order, config.labels,
            VisibleType::kGaussian),
      config_(config) {
  validate(config);
  const std::int64_t d = config.visible, h = config.hidden, nd = config.order * d;
  // Without labels (the factored CRBM) one constant input of 1 stands for them: z = R is then a
  // learned constant gating, the same model with style taken out.
  const std::int64_t z = config.style_features, l = std::max<std::int64_t>(1, config.labels);
  const auto& f = config.factors;
  const float fast = config.fast_rate, slow = config.slow_rate;
  const FactorSharing sh = config.sharing;
  const bool share_style = sh >= FactorSharing::kStyle,
             share_past = sh >= FactorSharing::kStylePast;
  const bool share_vis = sh >= FactorSharing::kStylePastVisible,
             share_hid = sh == FactorSharing::kFull;

  // Undirected (v, h, z).
  const std::size_t wv = add_parameter("Wv", d, f[0], fast, true, share_vis ? "Wv = Av" : "");
  const std::size_t wh = add_parameter("Wh", h, f[0], fast, true, share_hid ? "Wh = Bh" : "");
  const std::size_t wz =
      add_parameter("Wz", z, f[0], fast, true, share_style ? "Wz = Az = Bz" : "");
  // Autoregressive (v, p, z).
  const std::size_t av = share_vis ? wv : add_parameter("Av", d, f[1], slow, true);
  const std::size_t ap = add_parameter("Ap", nd, f[1], slow, true, share_past ? "Ap = Bp" : "");
  const std::size_t az = share_style ? wz : add_parameter("Az", z, f[1], slow, true);
  // Past -> hidden (p, z, h).
  const std::size_t bp = share_past ? ap : add_parameter("Bp", nd, f[2], fast, true);
  const std::size_t bz = share_style ? wz : add_parameter("Bz", z, f[2], fast, true);
  const std::size_t bh = share_hid ? wh : add_parameter("Bh", h, f[2], fast, true);
  if (config.linear_autoregression) linear_ = add_parameter("A", nd, d, slow, true);
  r_ = add_parameter("R", l, z, slow, true);
  a_ = add_parameter("a", 1, d, fast, false);
  b_ = add_parameter("b", 1, h, fast, false);
  interactions_ = {{{{{kV, wv}, {kH, wh}, {kZ, wz}}},
                    {{{kV, av}, {kP, ap}, {kZ, az}}},
                    {{{kP, bp}, {kZ, bz}, {kH, bh}}}}};
  Rng rng(config.seed, /*stream=*/0);
  for (auto& p : parameters()) {
    if (p.decay) init_gaussian(p, 0.0f, config.init_scale, rng);  // weights; biases stay 0
  }
  ones_h_ = backend.alloc(h, 1);
  ones_d_ = backend.alloc(d, 1);
  backend.fill(ones_h_, 1.0f);
  backend.fill(ones_d_, 1.0f);
}

std::map<std::string, std::string> FactoredConditionalRbm::hyperparameters() const {
  return {
      {"visible", std::to_string(config_.visible)},
      {"hidden", std::to_string(config_.hidden)},
      {"order", std::to_string(config_.order)},
      {"labels", std::to_string(config_.labels)},
      {"style_features", std::to_string(config_.style_features)},
      {"factors", std::to_string(config_.factors[0]) + "," + std::to_string(config_.factors[1]) +
                      "," + std::to_string(config_.factors[2])},
      {"sharing", sharing_name(config_.sharing)},
      {"fast_rate", std::to_string(config_.fast_rate)},
      {"slow_rate", std::to_string(config_.slow_rate)},
      {"init_scale", std::to_string(config_.init_scale)},
      {"linear_autoregression", config_.linear_autoregression ? "1" : "0"},
      {"seed", std::to_string(config_.seed)}};
}

void FactoredConditionalRbm::reserve(std::int64_t rows) {
  if (rows <= reserved_rows_) return;
  Backend& be = backend();
  const auto& ps = parameters();
  act_.assign(ps.size(), Tensor());
  msg_.assign(ps.size(), Tensor());
  for (const auto& group : interactions_) {
    for (const auto& side : group) {
      if (act_[side.param].empty()) {
        act_[side.param] = be.alloc(rows, ps[side.param].value.cols());
        msg_[side.param] = be.alloc(rows, ps[side.param].value.cols());
      }
    }
  }
  std::int64_t fmax = 0;
  for (auto f : config_.factors) fmax = std::max(fmax, f);
  tmp_f_ = be.alloc(rows, fmax);
  z_ = be.alloc(rows, config_.style_features);
  dz_ = be.alloc(rows, config_.style_features);
  vis_bias_ = be.alloc(rows, visible_dim());
  hid_bias_ = be.alloc(rows, hidden_dim());
  hid_in_ = be.alloc(rows, hidden_dim());
  vis_tmp_ = be.alloc(rows, visible_dim());
  if (collapsed_.empty()) {
    collapsed_ = be.alloc(visible_dim(), hidden_dim());
    gated_wv_ = be.alloc(visible_dim(), config_.factors[0]);
  }
  if (label_dim() == 0) {
    constant_label_ = be.alloc(rows, 1);
    be.fill(constant_label_, 1.0f);
  }
  reserved_rows_ = rows;
}

void FactoredConditionalRbm::check_rows(const char* op, const Tensor& t) const {
  if (t.rows() != rows_) {
    throw InvalidArgument(std::string("FCRBM::") + op + ": " + t.describe() +
                          " does not match the conditioned batch of " + std::to_string(rows_) +
                          " rows (call condition() first)");
  }
}

const Tensor& FactoredConditionalRbm::input(Var var, const Tensor& v, const Tensor& h) const {
  static const Tensor none;
  switch (var) {
    case kV:
      return v;
    case kH:
      return h;
    case kP:
      return past_;
    case kZ:
      return z_;  // full workspace; callers take rows(0, rows_)
  }
  return none;
}

// act(param) = x W for every factor weight whose variable is varying (v, h) or fixed (p, z).
void FactoredConditionalRbm::compute_acts(bool varying, const Tensor& v, const Tensor& h) {
  Backend& be = backend();
  std::vector<bool> done(parameters().size(), false);
  for (const auto& group : interactions_) {
    for (const auto& side : group) {
      const bool is_varying = side.var == kV || side.var == kH;
      if (is_varying != varying || done[side.param]) continue;
      if (side.var == kH && h.empty()) continue;
      if (side.var == kV && v.empty()) continue;
      done[side.param] = true;
      const Tensor x = side.var == kZ ? z_.rows(0, rows_) : input(side.var, v, h);
      be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, x, parameters()[side.param].value, 0.0f,
              act(side.param));
    }
  }
}

void FactoredConditionalRbm::gemm_bt(float alpha, const Tensor& x, std::size_t param, float beta,
                                     const Tensor& c) {
  if (use_transposed_) {
    backend().gemm(Transpose::kNo, Transpose::kNo, alpha, x, transposed_[param], beta, c);
  } else {
    backend().gemm(Transpose::kNo, Transpose::kYes, alpha, x, parameters()[param].value, beta, c);
  }
}

void FactoredConditionalRbm::condition(const Batch& batch) {
  const std::int64_t r = batch.size();
  if (batch.visible.cols() != visible_dim() || batch.past.rows() != r ||
      batch.past.cols() != order() * visible_dim() ||
      (label_dim() > 0 && (batch.labels.rows() != r || batch.labels.cols() != label_dim()))) {
    throw InvalidArgument("FCRBM::condition: need visible Bx" + std::to_string(visible_dim()) +
                          ", past Bx" + std::to_string(order() * visible_dim()) + ", labels Bx" +
                          std::to_string(label_dim()) + "; got visible " +
                          batch.visible.describe() + ", past " + batch.past.describe() +
                          ", labels " + batch.labels.describe());
  }
  reserve(r);
  rows_ = r;
  past_ = batch.past;
  labels_ = label_dim() > 0 ? batch.labels : constant_label_.rows(0, r);
  Backend& be = backend();
  auto& ps = parameters();
  // The transposes are made from the parameters as they are now, like the dynamic biases below:
  // up, down and the rest read them until the next condition().
  use_transposed_ = r >= kTransposedRows;
  if (use_transposed_) {
    if (transposed_.empty()) transposed_.assign(ps.size(), Tensor());
    for (const auto& group : interactions_) {
      for (const auto& side : group) {
        if (side.var == kP) continue;  // Ap and Bp are only read as stored
        Tensor& t = transposed_[side.param];
        if (t.empty()) t = be.alloc(ps[side.param].value.cols(), ps[side.param].value.rows());
      }
    }
    for (std::size_t p = 0; p < ps.size(); ++p) {
      if (!transposed_[p].empty()) be.transpose(ps[p].value, transposed_[p]);
    }
  }
  be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, labels_, ps[r_].value, 0.0f, z_.rows(0, r));
  compute_acts(false, Tensor(), Tensor());
  // Dynamic biases from the interactions whose other two sides are fixed (p and z).
  const auto& ar = interactions_[1];  // (v, p, z): a^ = a + (ypA .* yzA) Av^T
  const auto& ph = interactions_[2];  // (p, z, h): b^ = b + (ypB .* yzB) Bh^T
  const Tensor t1 = tmp_f_.view(r, ps[ar[0].param].value.cols());
  be.hadamard(act(ar[1].param), act(ar[2].param), t1);
  gemm_bt(1.0f, t1, ar[0].param, 0.0f, vis_bias_.rows(0, r));
  be.add_row_vector(vis_bias_.rows(0, r), ps[a_].value);
  if (linear_ != SIZE_MAX)
    be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, past_, ps[linear_].value, 1.0f,
            vis_bias_.rows(0, r));
  const Tensor t2 = tmp_f_.view(r, ps[ph[2].param].value.cols());
  be.hadamard(act(ph[0].param), act(ph[1].param), t2);
  gemm_bt(1.0f, t2, ph[2].param, 0.0f, hid_bias_.rows(0, r));
  be.add_row_vector(hid_bias_.rows(0, r), ps[b_].value);
  // Collapsed weights per label group, when the rule (or the forced path) says so.
  groups_.clear();
  if (!collapse(batch)) return;
  groups_ = batch.label_groups;
  const auto& un = interactions_[0];  // (v, h, z)
  // One G_g and G_g^T per group, from buffers kept for later batches.
  const std::size_t n = groups_.size();
  const std::int64_t d = visible_dim(), h = hidden_dim(), groups = static_cast<std::int64_t>(n);
  while (gt_pool_.size() < n) gt_pool_.push_back(be.alloc(h, d));
  group_gt_.assign(gt_pool_.begin(), gt_pool_.begin() + static_cast<std::ptrdiff_t>(n));
  group_g_.clear();
  if (mixes_label_weights(n)) {
    // The labels enter the style factors linearly (z Wz = y R Wz), and so G: each label's own
    // G_s from its factors R_s Wz, then G_g = sum_s y_gs G_s for each group's labels y_g (its
    // first row's) as one product, n x L times L x (D H).
    const std::int64_t l = label_dim();
    if (label_g_.empty()) {
      label_gates_ = be.alloc(l, config_.factors[0]);
      label_g_ = be.alloc(l, d * h);
    }
    if (mixed_g_.rows() < groups) {
      mixed_g_ = be.alloc(groups, d * h);
      group_labels_ = be.alloc(groups, l);
    }
    be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, ps[r_].value, ps[un[2].param].value, 0.0f,
            label_gates_);
    for (std::int64_t s = 0; s < l; ++s)
      collapse_weights(label_gates_.row(s), label_g_.row(s).reshaped(d, h));
    for (std::int64_t g = 0; g < groups; ++g)
      be.copy(labels_.row(groups_[static_cast<std::size_t>(g)]), group_labels_.row(g));
    be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, group_labels_.rows(0, groups), label_g_, 0.0f,
            mixed_g_.rows(0, groups));
    for (std::int64_t g = 0; g < groups; ++g) group_g_.push_back(mixed_g_.row(g).reshaped(d, h));
  } else {
    while (g_pool_.size() < n) g_pool_.push_back(be.alloc(d, h));
    group_g_.assign(g_pool_.begin(), g_pool_.begin() + static_cast<std::ptrdiff_t>(n));
    for (std::size_t g = 0; g < n; ++g) {
      // The group's style factors from its first row (every row of a group has its labels).
      collapse_weights(act(un[2].param).rows(groups_[g], 1), group_g_[g]);
    }
  }
  for (std::size_t g = 0; g < n; ++g) be.transpose(group_g_[g], group_gt_[g]);
}

std::pair<double, double> FactoredConditionalRbm::group_weights_costs(std::size_t groups) const {
  // Multiply-adds of making the groups' G: directly, D F H each; as mixtures of the labels' own,
  // D F H per label and then L D H per group.
  const double d = static_cast<double>(visible_dim()), h = static_cast<double>(hidden_dim());
  const double f = static_cast<double>(config_.factors[0]), l = static_cast<double>(label_dim());
  const double n = static_cast<double>(groups);
  return {n * d * f * h, l * d * f * h + n * l * d * h};
}

bool FactoredConditionalRbm::mixes_label_weights(std::size_t groups) const {
  const auto cost = group_weights_costs(groups);
  return label_dim() > 0 && cost.second < cost.first;
}

void FactoredConditionalRbm::collapse_weights(const Tensor& gate, const Tensor& out) {
  Backend& be = backend();
  const auto& un = interactions_[0];  // (v, h, z)
  const auto& ps = parameters();
  // Wv diag(gate): every row of Wv times the style factors, then G = (Wv diag(gate)) Wh^T.
  be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, ones_d_, gate, 0.0f, gated_wv_);
  be.hadamard(ps[un[0].param].value, gated_wv_, gated_wv_);
  gemm_bt(1.0f, gated_wv_, un[1].param, 0.0f, out);
}

bool FactoredConditionalRbm::collapse(const Batch& batch) const {
  const auto& groups = batch.label_groups;
  if (chain_path_ == ChainPath::kFactored || groups.empty() || label_dim() == 0) return false;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if ((g == 0 && groups[g] != 0) || (g > 0 && groups[g] <= groups[g - 1]) || groups[g] >= rows_) {
      throw InvalidArgument(
          "FCRBM::condition: label_groups must start at 0 and ascend within the " +
          std::to_string(rows_) + " rows of the batch");
    }
  }
  if (chain_path_ == ChainPath::kCollapsed) return true;
  if (batch.passes < 1 || backend().name() != "cpu") return false;
  // Multiply-adds: factored F (D + H) per row and pass; collapsed D H per row and pass after
  // making the groups' G, the cheaper way (group_weights_costs).
  const double d = static_cast<double>(visible_dim()), h = static_cast<double>(hidden_dim());
  const double f = static_cast<double>(config_.factors[0]), rows = static_cast<double>(rows_);
  const double passes = batch.passes;
  const auto cost = group_weights_costs(groups.size());
  return std::min(cost.first, cost.second) + passes * rows * d * h < passes * rows * f * (d + h);
}

void FactoredConditionalRbm::up(const Tensor& v, const Tensor& prob, const Tensor& sample,
                                RandomDraw draw) {
  check_rows("up", v);
  Backend& be = backend();
  const auto& un = interactions_[0];  // (v, h, z)
  const auto& ps = parameters();
  const Tensor in = hid_in_.rows(0, rows_);
  if (groups_.empty()) {
    const Tensor yvf = msg_[un[0].param].rows(0, rows_);  // scratch of width F0
    be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, v, ps[un[0].param].value, 0.0f, yvf);
    be.hadamard(yvf, act(un[2].param), yvf);
    be.copy(hid_bias_.rows(0, rows_), in);
    gemm_bt(1.0f, yvf, un[1].param, 1.0f, in);
  } else {
    be.copy(hid_bias_.rows(0, rows_), in);
    be.gemm_groups(groups_, v, group_g_, 1.0f, in);  // in_g += v_g G_g
  }
  if (sample.empty()) {
    be.sigmoid(in, prob);
  } else {
    be.sigmoid_bernoulli(in, prob, sample, draw);
  }
}

void FactoredConditionalRbm::down(const Tensor& h, const Tensor& mean) {
  check_rows("down", h);
  Backend& be = backend();
  const auto& un = interactions_[0];
  const auto& ps = parameters();
  be.copy(vis_bias_.rows(0, rows_), mean);
  if (!groups_.empty()) {
    be.gemm_groups(groups_, h, group_gt_, 1.0f, mean);  // mean_g += h_g G_g^T
    return;
  }
  const Tensor yhf = msg_[un[1].param].rows(0, rows_);  // scratch of width F0
  be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, h, ps[un[1].param].value, 0.0f, yhf);
  be.hadamard(yhf, act(un[2].param), yhf);
  gemm_bt(1.0f, yhf, un[0].param, 1.0f, mean);
}

void FactoredConditionalRbm::gibbs_step(const Tensor& v, const Tensor& prob, const Tensor& sample,
                                        RandomDraw draw) {
  check_rows("gibbs_step", v);
  if (!groups_.empty()) {  // up() and down() on the groups' collapsed weights
    Model::gibbs_step(v, prob, sample, draw);
    return;
  }
  Backend& be = backend();
  const auto& un = interactions_[0];  // (v, h, z)
  const auto& ps = parameters();
  // up(): yvf = (v Wv) .* yz; the hiddens; yhf = (h Wh) .* yz in the same buffer; then down().
  const Tensor yf = msg_[un[0].param].rows(0, rows_);
  be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, v, ps[un[0].param].value, 0.0f, yf);
  if (use_transposed_) {  // Wh^T stored F x H: op(W) = W
    be.gibbs_hidden(yf, act(un[2].param), Transpose::kNo, transposed_[un[1].param],
                    hid_bias_.rows(0, rows_), prob, sample, draw, yf);
  } else {
    be.gibbs_hidden(yf, act(un[2].param), Transpose::kYes, ps[un[1].param].value,
                    hid_bias_.rows(0, rows_), prob, sample, draw, yf);
  }
  be.copy(vis_bias_.rows(0, rows_), v);
  gemm_bt(1.0f, yf, un[0].param, 1.0f, v);
}

void FactoredConditionalRbm::gibbs_chain(const Tensor& v, const Tensor& prob, const Tensor& sample,
                                         int steps, Rng& rng) {
  check_rows("gibbs_chain", v);
  const double d = static_cast<double>(visible_dim()), h = static_cast<double>(hidden_dim());
  const double f = static_cast<double>(config_.factors[0]);
  // Multiply-adds per row: factored 2 F (D + H) per step; collapsed D F H once, 2 D H per step.
  const bool collapse = rows_ == 1 && d * f * h + steps * 2.0 * d * h < steps * 2.0 * f * (d + h);
  if (!collapse) {
    Model::gibbs_chain(v, prob, sample, steps, rng);
    return;
  }
  Backend& be = backend();
  const auto& un = interactions_[0];               // (v, h, z)
  collapse_weights(act(un[2].param), collapsed_);  // this row's G = Wv diag(z Wz) Wh^T
  be.gibbs_hidden(v, Tensor(), Transpose::kNo, collapsed_, hid_bias_.rows(0, 1), prob, sample,
                  rng.next_run(sample.size(), steps), v, vis_bias_.rows(0, 1),
                  steps);  // steps >= 1 here
}

void FactoredConditionalRbm::statistics(const Tensor& v, const Tensor& h, float scale,
                                        bool accumulate) {
  check_rows("statistics", v);
  check_rows("statistics", h);
  Backend& be = backend();
  auto& ps = parameters();
  compute_acts(true, v, h);
  // msg(param) = sum over the sides using param of (product of the other two sides' acts).
  std::vector<bool> started(ps.size(), false);
  for (const auto& group : interactions_) {
    for (int s = 0; s < 3; ++s) {
      const std::size_t p = group[s].param;
      const Tensor other1 = act(group[(s + 1) % 3].param), other2 = act(group[(s + 2) % 3].param);
      if (!started[p]) {
        be.hadamard(other1, other2, msg_[p].rows(0, rows_));
        started[p] = true;
      } else {
        const Tensor t = tmp_f_.view(rows_, other1.cols());
        be.hadamard(other1, other2, t);
        be.axpby(1.0f, t, 1.0f, msg_[p].rows(0, rows_));
      }
    }
  }
  // Gradients: x^T msg for each distinct factor weight; dz = sum msg W^T for the style weights.
  const float beta = accumulate ? 1.0f : 0.0f;
  std::vector<bool> done(ps.size(), false);
  bool dz_started = false;
  for (const auto& group : interactions_) {
    for (const auto& side : group) {
      if (done[side.param]) continue;
      done[side.param] = true;
      const Tensor msg = msg_[side.param].rows(0, rows_);
      const Tensor x = side.var == kZ ? z_.rows(0, rows_) : input(side.var, v, h);
      be.gemm(Transpose::kYes, Transpose::kNo, scale, x, msg, beta, ps[side.param].gradient);
      if (side.var == kZ) {
        gemm_bt(1.0f, msg, side.param, dz_started ? 1.0f : 0.0f, dz_.rows(0, rows_));
        dz_started = true;
      }
    }
  }
  be.gemm(Transpose::kYes, Transpose::kNo, scale, labels_, dz_.rows(0, rows_), beta,
          ps[r_].gradient);
  // The unfactored term: -dE/dA = p^T v.
  if (linear_ != SIZE_MAX)
    be.gemm(Transpose::kYes, Transpose::kNo, scale, past_, v, beta, ps[linear_].gradient);
  // Biases: -dE/da = v - a, -dE/db = h.
  be.column_sums(v, ps[a_].gradient, scale, beta);
  be.axpby(-scale * static_cast<float>(rows_), ps[a_].value, 1.0f, ps[a_].gradient);
  be.column_sums(h, ps[b_].gradient, scale, beta);
}

void FactoredConditionalRbm::free_energy(const Tensor& v, const Tensor& out) {
  check_rows("free_energy", v);
  if (out.rows() != rows_ || out.cols() != 1) {
    throw InvalidArgument("FCRBM::free_energy: out must be " + std::to_string(rows_) + "x1");
  }
  Backend& be = backend();
  const auto& un = interactions_[0];
  const auto& ps = parameters();
  // hidden input
  const Tensor yvf = msg_[un[0].param].rows(0, rows_);
  const Tensor in = hid_in_.rows(0, rows_), tmp = vis_tmp_.rows(0, rows_);
  be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, v, ps[un[0].param].value, 0.0f, yvf);
  be.hadamard(yvf, act(un[2].param), yvf);
  be.copy(hid_bias_.rows(0, rows_), in);
  gemm_bt(1.0f, yvf, un[1].param, 1.0f, in);
  be.softplus(in, in);
  be.gemm(Transpose::kNo, Transpose::kNo, -1.0f, in, ones_h_, 0.0f, out);
  // + 0.5 |v - a|^2 - v.(a^ - a)
  be.copy(v, tmp);
  be.add_row_vector(tmp, ps[a_].value, -1.0f);
  be.hadamard(tmp, tmp, tmp);
  be.gemm(Transpose::kNo, Transpose::kNo, 0.5f, tmp, ones_d_, 1.0f, out);
  be.copy(vis_bias_.rows(0, rows_), tmp);
  be.add_row_vector(tmp, ps[a_].value, -1.0f);
  be.hadamard(tmp, v, tmp);
  be.gemm(Transpose::kNo, Transpose::kNo, -1.0f, tmp, ones_d_, 1.0f, out);
}

}  // namespace crbm
