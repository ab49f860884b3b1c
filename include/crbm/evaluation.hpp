// One-step-ahead prediction scores and their baselines (REFERENCE.md, "Evaluation protocol").
#pragma once

#include <cstdint>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/sequence_data.hpp"

namespace crbm {

/// Errors of predictions against the true frames.
struct PredictionScore {
  double mean_sum_squared = 0;  ///< mean over frames of the sum over dims of squared error
  double rms = 0;               ///< root of the mean over frames and dims of squared error
  std::vector<double> rms_per_dim;
  std::int64_t frames = 0;
};

/// Scores predictions (count x D, row-major) of `frames` against the true rows of `truth`
/// (all frames x D, the host copy of the data).
CRBM_API PredictionScore score_predictions(const std::vector<float>& predicted,
                                           const std::vector<float>& truth, std::int64_t dim,
                                           const std::vector<std::int32_t>& frames);

/// The previous-frame baseline: frame t predicted as frame t - 1.
CRBM_API std::vector<float> previous_frame_predictions(const std::vector<float>& truth,
                                                       std::int64_t dim,
                                                       const std::vector<std::int32_t>& frames);

/// A linear autoregressive model of order n, x_t = c + sum_k x_{t-k} A_k, fitted by least
/// squares (with a tiny ridge for stability) on the valid frames of training sequences.
class CRBM_API AutoregressiveBaseline {
 public:
  AutoregressiveBaseline(const std::vector<HostSequence>& training, int order);
  /// Predictions for `frames` of the concatenated host frames `truth` (each with n of history).
  std::vector<float> predict(const std::vector<float>& truth,
                             const std::vector<std::int32_t>& frames) const;
  int order() const { return order_; }

 private:
  int order_;
  std::int64_t dim_;
  std::vector<double> coef_;  // (n*D + 1) x D, row-major; last row is the constant
};

}  // namespace crbm
