#include "crbm/evaluation.hpp"

#include <cmath>

#include "crbm/error.hpp"

namespace crbm {

PredictionScore score_predictions(const std::vector<float>& predicted,
                                  const std::vector<float>& truth, std::int64_t dim,
                                  const std::vector<std::int32_t>& frames) {
  if (static_cast<std::int64_t>(predicted.size()) !=
      static_cast<std::int64_t>(frames.size()) * dim) {
    throw InvalidArgument("score_predictions: predictions do not match the frames");
  }
  PredictionScore s;
  s.frames = static_cast<std::int64_t>(frames.size());
  s.rms_per_dim.assign(static_cast<std::size_t>(dim), 0.0);
  double total = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    for (std::int64_t d = 0; d < dim; ++d) {
      const double e = predicted[i * dim + d] - truth[frames[i] * dim + d];
      total += e * e;
      s.rms_per_dim[static_cast<std::size_t>(d)] += e * e;
    }
  }
  const double n = std::max<double>(1.0, double(frames.size()));
  s.mean_sum_squared = total / n;
  s.rms = std::sqrt(total / (n * double(dim)));
  for (auto& v : s.rms_per_dim) v = std::sqrt(v / n);
  return s;
}

std::vector<float> previous_frame_predictions(const std::vector<float>& truth, std::int64_t dim,
                                              const std::vector<std::int32_t>& frames) {
  std::vector<float> out;
  out.reserve(frames.size() * static_cast<std::size_t>(dim));
  for (auto f : frames) {
    out.insert(out.end(), truth.begin() + (f - 1) * dim, truth.begin() + f * dim);
  }
  return out;
}

}  // namespace crbm
