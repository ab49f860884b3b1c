// Linear autoregression fitted by least squares: the AR(n) baseline that predictions are scored
// against, and a starting point for the autoregressive weights of a model (the CRBM's A, the
// FCRBM's unfactored term). Host-side, in double precision.
#pragma once

#include <cstdint>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/host_sequence.hpp"
#include "crbm/model.hpp"

namespace crbm {

/// A linear autoregressive model of order n, x_t = c + sum_k x_{t-k} A_k, fitted by least
/// squares (with a tiny ridge for stability) on the valid frames of training sequences.
class CRBM_API AutoregressiveBaseline {
 public:
  AutoregressiveBaseline(const std::vector<HostSequence>& training, int order);
  /// A fit from its coefficients ((order * dim + 1) x dim, row-major, the constant last), e.g.
  /// as a model file stores them. InvalidArgument when the count does not match.
  AutoregressiveBaseline(int order, std::int64_t dim, std::vector<double> coefficients);
  /// Predictions for `frames` of the concatenated host frames `truth` (each with n of history).
  std::vector<float> predict(const std::vector<float>& truth,
                             const std::vector<std::int32_t>& frames) const;
  int order() const { return order_; }
  std::int64_t dim() const { return dim_; }
  const std::vector<double>& coefficients() const { return coef_; }
  /// Frames with a full history that the fit was made on (0 for one made from coefficients).
  std::int64_t samples() const { return samples_; }

 private:
  int order_;
  std::int64_t dim_;
  std::vector<double> coef_;  // (n*D + 1) x D, row-major; last row is the constant
  std::int64_t samples_ = 0;
};

/// Starts a model's autoregressive weights at `fit`: the parameter "A" (order * D x D, the past
/// to the visible mean, as the CRBM's and the FCRBM's unfactored term are laid out) takes the
/// fit's coefficients and the visible bias "a" its constant; nothing else changes. The fit's
/// order and dim must match the model's. InvalidArgument when they differ or the model has no
/// such "A" (an FCRBM without FcrbmConfig::linear_autoregression, a DBN layer's binary input).
CRBM_API void initialise_autoregression(Model& model, const AutoregressiveBaseline& fit);

}  // namespace crbm
