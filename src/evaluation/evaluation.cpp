#include "crbm/evaluation.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "crbm/error.hpp"

namespace crbm {

PredictionScore score_predictions(const std::vector<float>& predicted,
                                  const std::vector<float>& truth, std::int64_t dim,
                                  const std::vector<std::int32_t>& frames) {
  if (static_cast<std::int64_t>(predicted.size()) != static_cast<std::int64_t>(frames.size()) * dim) {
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

AutoregressiveBaseline::AutoregressiveBaseline(const std::vector<HostSequence>& training, int order)
    : order_(order), dim_(training.empty() ? 0 : training[0].dim) {
  if (order < 1 || training.empty()) throw InvalidArgument("AR baseline: need order >= 1 and data");
  const std::int64_t in = order * dim_ + 1;
  Eigen::MatrixXd xtx = Eigen::MatrixXd::Zero(in, in), xty = Eigen::MatrixXd::Zero(in, dim_);
  Eigen::VectorXd x(in);
  std::int64_t samples = 0;
  for (const auto& s : training) {
    for (std::int64_t t = order; t < s.rows; ++t) {
      for (int k = 0; k < order; ++k)
        for (std::int64_t d = 0; d < dim_; ++d)
          x(k * dim_ + d) = s.frames[static_cast<std::size_t>((t - order + k) * dim_ + d)];
      x(in - 1) = 1.0;
      xtx.selfadjointView<Eigen::Lower>().rankUpdate(x);
      for (std::int64_t d = 0; d < dim_; ++d) xty.col(d) += x * s.frames[static_cast<std::size_t>(t * dim_ + d)];
      ++samples;
    }
  }
  if (samples == 0) throw InvalidArgument("AR baseline: no frame has a full history");
  samples_ = samples;
  xtx = xtx.selfadjointView<Eigen::Lower>();
  xtx.diagonal().array() += 1e-6 * (xtx.trace() / double(in));
  const Eigen::MatrixXd coef = xtx.ldlt().solve(xty);
  coef_.resize(static_cast<std::size_t>(in * dim_));
  for (std::int64_t r = 0; r < in; ++r)
    for (std::int64_t c = 0; c < dim_; ++c) coef_[static_cast<std::size_t>(r * dim_ + c)] = coef(r, c);
}

AutoregressiveBaseline::AutoregressiveBaseline(int order, std::int64_t dim, std::vector<double> coefficients)
    : order_(order), dim_(dim), coef_(std::move(coefficients)) {
  if (order < 1 || dim < 1 || static_cast<std::int64_t>(coef_.size()) != (order * dim + 1) * dim) {
    throw InvalidArgument("AR baseline: " + std::to_string(coef_.size()) + " coefficients for order " + std::to_string(order) +
                          " and " + std::to_string(dim) + " dims, need " + std::to_string((order * dim + 1) * dim));
  }
}

std::vector<float> AutoregressiveBaseline::predict(const std::vector<float>& truth,
                                                   const std::vector<std::int32_t>& frames) const {
  const std::int64_t in = order_ * dim_ + 1;
  std::vector<float> out(frames.size() * static_cast<std::size_t>(dim_));
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const std::int64_t t = frames[i];
    if (t < order_) throw InvalidArgument("AR baseline: frame without history");
    for (std::int64_t d = 0; d < dim_; ++d) {
      double v = coef_[static_cast<std::size_t>((in - 1) * dim_ + d)];
      for (std::int64_t j = 0; j < in - 1; ++j) {
        v += coef_[static_cast<std::size_t>(j * dim_ + d)] * truth[static_cast<std::size_t>((t - order_) * dim_ + j)];
      }
      out[i * dim_ + d] = static_cast<float>(v);
    }
  }
  return out;
}

}  // namespace crbm
