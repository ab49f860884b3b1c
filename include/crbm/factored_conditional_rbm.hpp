// Factored conditional RBM with style-gated three-way interactions (Taylor & Hinton, ICML 2009).
//
// Style features z = y R (R is L x Z). Three factored interactions, each with its own factors:
//   undirected     (v, h, z):  yv = v Wv, yh = h Wh, yz = z Wz      term  sum_f yv yh yz
//   autoregressive (v, p, z):  yvA = v Av, ypA = p Ap, yzA = z Az   term  sum_f yvA ypA yzA
//   past->hidden   (p, z, h):  ypB = p Bp, yzB = z Bz, yhB = h Bh   term  sum_f ypB yzB yhB
//   E = 0.5 |v - a|^2 - b.h - (the three terms)
//   p(h = 1 | .) = sigma(b + (ypB .* yzB) Bh^T + (yv .* yz) Wh^T)
//   E[v | .]     = a + (ypA .* yzA) Av^T + (yh .* yz) Wv^T
// Optionally (FcrbmConfig::linear_autoregression) an unfactored, style-independent term beside
// the factored one, as the CRBM's: E = ... - v.(p A), so E[v | .] gains p A (A is n*D x D).
// Every weight matrix maps its variable to factors (rows: the variable's units, cols: factors).
#pragma once

#include <array>
#include <cstdint>
#include <utility>

#include "crbm/model.hpp"

namespace crbm {

/// Which factor weights the three interactions share (docs/models.md: the sharing variants).
enum class FactorSharing {
  kNone,              ///< separate Wz, Az, Bz
  kStyle,             ///< Wz = Az = Bz (the release's default)
  kStylePast,         ///< and Ap = Bp
  kStylePastVisible,  ///< and Wv = Av
  kFull,              ///< and Wh = Bh: style, past, visible and hidden factor weights shared
};

CRBM_API const char* sharing_name(FactorSharing sharing);
/// Parses "none", "style", "style-past", "style-past-visible", "full" (throws InvalidArgument
/// listing them).
CRBM_API FactorSharing parse_sharing(const std::string& name);

/// Hyperparameters of an FCRBM; defaults are Taylor & Hinton's release (60 fps motion).
struct FcrbmConfig {
  std::int64_t visible = 0;           ///< D, required
  std::int64_t hidden = 600;          ///< H
  int order = 12;                     ///< n
  std::int64_t labels = 0;            ///< L: style labels or real-valued controls; 0 gives the
                                      ///< releases' factored CRBM (no style; type "factored-crbm")
  std::int64_t style_features = 100;  ///< Z
  /// Factors of the undirected, autoregressive and past->hidden interactions.
  std::array<std::int64_t, 3> factors = {200, 200, 200};
  FactorSharing sharing = FactorSharing::kStyle;
  float fast_rate = 1e-2f;   ///< Wv, Wz, Wh, Bp, Bz, Bh and the biases
  float slow_rate = 1e-3f;   ///< Av, Ap, Az and R
  float init_scale = 0.01f;  ///< weights start as init_scale * N(0, 1)
  /// Adds the unfactored autoregressive term A (n*D x D, learnt at slow_rate), which
  /// initialise_autoregression can start at a least-squares fit (docs/models.md).
  bool linear_autoregression = false;
  std::uint64_t seed = 1;
};

/// How up() and down() run over a batch whose rows come in runs of equal labels
/// (Batch::label_groups): kAuto by the cost rule of condition(), or forced.
enum class ChainPath {
  kAuto,       ///< collapsed where the rule says it costs less (docs/performance.md)
  kFactored,   ///< always the factored products
  kCollapsed,  ///< collapsed whenever the batch has label groups
};

CRBM_API const char* chain_path_name(ChainPath path);
/// Parses "auto", "factored", "collapsed" (throws InvalidArgument listing them).
CRBM_API ChainPath parse_chain_path(const std::string& name);

class CRBM_API FactoredConditionalRbm : public Model {
 public:
  /// Throws InvalidArgument for D, H, L, Z or a factor count < 1, order < 1, shared groups with
  /// different factor counts, or non-finite rates. Init: every weight init_scale * N(0,1) (the
  /// release: 0.01), biases 0.
  FactoredConditionalRbm(Backend& backend, const FcrbmConfig& config);

  /// "fcrbm", or "factored-crbm" without labels (FcrbmConfig::labels = 0).
  std::string type() const override { return label_dim() > 0 ? "fcrbm" : "factored-crbm"; }
  const FcrbmConfig& config() const { return config_; }
  std::map<std::string, std::string> hyperparameters() const override;
  void reserve(std::int64_t rows) override;
  bool positive_phase_uses_samples() const override { return false; }
  /// With Batch::label_groups and enough passes to follow, up() and down() may run each group on
  /// its collapsed weights G_g = Wv diag(z_g Wz) Wh^T (D x H, with G_g^T beside it), made here:
  /// 2 D H multiply-adds per row and pass instead of 2 F (D + H), after D F H per group (or,
  /// with more groups than labels, D F H per label and each group's G as its labels' mixture of
  /// theirs, when that costs less: blends' labels). The
  /// rule: when that costs fewer multiply-adds over Batch::passes, on the CPU backend only (on
  /// PoCL the groups' smaller products ran slower: docs/performance.md). The same
  /// distribution with the same draws; rounded differently.
  void condition(const Batch& batch) override;
  bool groups_rows_by_label() const override { return label_dim() > 0; }
  void set_chain_path(ChainPath path) { chain_path_ = path; }
  ChainPath chain_path() const { return chain_path_; }
  /// Whether the batch conditioned last runs collapsed per label group.
  bool collapsed_by_group() const { return !groups_.empty(); }
  /// Whether its groups' G were mixed from each label's own G (with more groups than labels
  /// that costs less: L D F H + n L D H multiply-adds instead of n D F H).
  bool mixed_by_label() const { return !groups_.empty() && mixes_label_weights(groups_.size()); }
  void up(const Tensor& v, const Tensor& prob, const Tensor& sample, RandomDraw draw) override;
  void down(const Tensor& h, const Tensor& mean) override;
  void gibbs_step(const Tensor& v, const Tensor& prob, const Tensor& sample,
                  RandomDraw draw) override;
  /// For one row and enough steps, the chain runs on the collapsed weights
  /// G = Wv diag(z Wz) Wh^T (D x H) of the conditioned style, as a CRBM would: 2 D H multiply-adds
  /// per step instead of 2 F (D + H), after D F H once.
  void gibbs_chain(const Tensor& v, const Tensor& prob, const Tensor& sample, int steps,
                   Rng& rng) override;
  void statistics(const Tensor& v, const Tensor& h, float scale, bool accumulate) override;
  void free_energy(const Tensor& v, const Tensor& out) override;

  /// The variables of the three interactions.
  enum Var { kV = 0, kH = 1, kP = 2, kZ = 3 };

 private:
  struct Side {
    Var var;
    std::size_t param;  // index into parameters()
  };
  // interactions_[g] = the three sides of group g (0 undirected, 1 autoregressive, 2 past->hidden)
  std::array<std::array<Side, 3>, 3> interactions_{};
  void check_rows(const char* op, const Tensor& t) const;
  const Tensor& input(Var var, const Tensor& v, const Tensor& h) const;
  Tensor act(std::size_t param) const { return act_[param].rows(0, rows_); }
  void compute_acts(bool varying, const Tensor& v, const Tensor& h);
  /// c = alpha x W^T + beta c for the factor weight `param` (a weight read transposed): through
  /// its stored transpose when condition() made one, else as an A B^T product.
  void gemm_bt(float alpha, const Tensor& x, std::size_t param, float beta, const Tensor& c);
  /// Whether the conditioned batch runs collapsed per label group (checks the groups).
  bool collapse(const Batch& batch) const;
  /// out (D x H) = Wv diag(gate) Wh^T for a 1 x F row of style factors: the collapsed weights of
  /// one style, for one generated stream (gibbs_chain) or one label group (condition()).
  void collapse_weights(const Tensor& gate, const Tensor& out);
  /// Multiply-adds of making `groups` groups' G directly (first) and as mixtures of each label's
  /// own G (second); condition() takes the cheaper.
  std::pair<double, double> group_weights_costs(std::size_t groups) const;
  bool mixes_label_weights(std::size_t groups) const;

  FcrbmConfig config_;
  std::size_t a_ = 0, b_ = 0, r_ = 0;
  std::size_t linear_ = SIZE_MAX;  // the unfactored A, when linear_autoregression
  std::int64_t rows_ = 0;
  Tensor past_, labels_;
  std::vector<Tensor> act_;  // per parameter: its variable times it (R x F), factor weights only
  std::vector<Tensor> msg_;  // per parameter: summed products of the other two sides
  Tensor tmp_f_, z_, dz_, vis_bias_, hid_bias_, hid_in_, vis_tmp_, ones_h_, ones_d_;
  Tensor constant_label_;        // rows x 1 of ones: the input in place of labels without labels
  Tensor collapsed_, gated_wv_;  // gibbs_chain's G (D x H) and Wv diag(z Wz) (D x F)
  // Per factor weight read as W^T (Wv, Wh, Av, Bh, Wz): its transpose, made by condition() for a
  // batch of at least kTransposedRows rows, so that those products run as x W^T = x (W^T) with
  // op(B) = B (faster on the CPU backend's libxsmm; docs/performance.md).
  std::vector<Tensor> transposed_;
  bool use_transposed_ = false;
  ChainPath chain_path_ = ChainPath::kAuto;
  // When the conditioned batch runs collapsed: where its label groups begin, and per group G_g
  // (D x H) and G_g^T (H x D); empty groups_: the factored products.
  std::vector<std::int64_t> groups_;
  std::vector<Tensor> group_g_, group_gt_;  // the conditioned batch's, from the pools below
  std::vector<Tensor> g_pool_, gt_pool_;    // every G_g and G_g^T made so far, kept for reuse
  // When more groups than labels make mixing cheaper: each label's style factors R_s Wz (L x F)
  // and G_s (a row of D H), the groups' labels (n x L) and their G_g (a row of D H each).
  Tensor label_gates_, label_g_, group_labels_, mixed_g_;
};

}  // namespace crbm
