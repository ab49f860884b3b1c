// Conditional RBM (Taylor, Hinton & Roweis 2006) and the plain RBM it builds on.
//
//   E(v, h | p) = 0.5 |v - a|^2 - v.(p A) - h.(b + p B) - v W h     (Gaussian visibles)
//   E(v, h | p) = -v.(a + p A) - h.(b + p B) - v W h                 (binary visibles)
//   p(h = 1 | v, p) = sigma(b + v W + p B)
//   E[v | h, p]     = a + h W^T + p A  (Gaussian),  sigma(a + h W^T + p A)  (binary)
// W is D x H, A is nD x D, B is nD x H, p = [v(t-n) ... v(t-1)]. The directed past terms act as
// dynamic biases; an RBM is the same model with order 0.
//
// With labels (CrbmConfig::labels = L > 0) this is the "style as effective biases" model: the
// style labels y (L) are further conditioning inputs, -v.(y Lv) - h.(y Lh) in the energy, so a
// style moves only the biases of v and h, never their interactions (the FCRBM's contrast).
//
// Gated (CrbmConfig::gated, needs labels): the unfactored gated CRBM (after Memisevic & Hinton
// 2007), whose v-h weights are a full three-way tensor over (v, h, y): the term -v W h becomes
//   - sum_ijl W(i L + l, j) v_i y_l h_j,      W is (D L) x H,
// so each style has its own D x H interaction matrix and blends mix them. The tensor grows as
// D x H x L; sizes above CrbmConfig::max_gated_weight_bytes are refused.
#pragma once

#include <cstdint>
#include <memory>

#include "crbm/model.hpp"

namespace crbm {

/// Hyperparameters of a CRBM; defaults are Taylor's CRBM demo (MIT walking data, 30 fps).
struct CrbmConfig {
  std::int64_t visible = 0;   ///< D, required
  std::int64_t hidden = 150;  ///< H
  int order = 3;              ///< n, frames of history
  std::int64_t labels = 0;    ///< L: style labels as extra bias inputs (0: none)
  bool gated = false;         ///< the three-way (v, h, y) weights of the gated CRBM
  std::int64_t max_gated_weight_bytes = std::int64_t(256) << 20;  ///< refuse larger tensors
  VisibleType visible_type = VisibleType::kGaussian;
  float learning_rate = 1e-3f;  ///< for W, A, B and both biases
  std::uint64_t seed = 1;       ///< initialisation stream
};

class CRBM_API ConditionalRbm : public Model {
 public:
  /// A CRBM on `backend`. Throws InvalidArgument for D < 1, H < 1, order < 1 or a non-finite
  /// learning rate. Init: W, A, B, a ~ 0.01 N(0,1); b ~ -1 + 0.01 N(0,1) (the demo's).
  ConditionalRbm(Backend& backend, const CrbmConfig& config);

  /// "rbm" (order 0), "crbm", "style-crbm" (with labels) or "gated-crbm".
  std::string type() const override {
    return order() == 0      ? "rbm"
           : config_.gated   ? "gated-crbm"
           : label_dim() > 0 ? "style-crbm"
                             : "crbm";
  }
  const CrbmConfig& config() const { return config_; }
  std::map<std::string, std::string> hyperparameters() const override;
  void reserve(std::int64_t rows) override;
  bool positive_phase_uses_samples() const override { return true; }
  void condition(const Batch& batch) override;
  void up(const Tensor& v, const Tensor& prob, const Tensor& sample, RandomDraw draw) override;
  void down(const Tensor& h, const Tensor& mean) override;
  void gibbs_step(const Tensor& v, const Tensor& prob, const Tensor& sample,
                  RandomDraw draw) override;
  void gibbs_chain(const Tensor& v, const Tensor& prob, const Tensor& sample, int steps,
                   Rng& rng) override;
  void statistics(const Tensor& v, const Tensor& h, float scale, bool accumulate) override;
  void free_energy(const Tensor& v, const Tensor& out) override;

 protected:
  struct Unchecked {};
  ConditionalRbm(Backend& backend, const CrbmConfig& config, Unchecked);

 private:
  void check_rows(const char* op, const Tensor& t) const;
  /// in = b^ + (v W, or (v (x) y) W when gated).
  void hidden_input(const Tensor& v, const Tensor& in);
  CrbmConfig config_;
  std::size_t w_, a_, b_, A_ = 0, B_ = 0, Lv_ = 0, Lh_ = 0;  // parameter indices
  Tensor past_;                 // the conditioned batch's past (a view, B x nD)
  Tensor labels_;               // the conditioned batch's labels (B x L)
  std::int64_t rows_ = 0;       // rows of the conditioned batch
  Tensor vis_bias_, hid_bias_;  // a^ (R x D), b^ (R x H)
  Tensor hid_in_, vis_tmp_, ones_h_, ones_d_;
  Tensor outer_, gated_tmp_;  // gated: v (x) y and h W^T (R x DL)
};

/// An RBM: a ConditionalRbm of order 0 (no past). type() is "rbm".
class CRBM_API Rbm : public ConditionalRbm {
 public:
  Rbm(Backend& backend, std::int64_t visible, std::int64_t hidden,
      VisibleType visible_type = VisibleType::kBinary, float learning_rate = 1e-3f,
      std::uint64_t seed = 1);
};

}  // namespace crbm
