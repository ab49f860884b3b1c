// The least-squares AR(n) fit (autoregression.hpp).
#include "crbm/autoregression.hpp"

#include <Eigen/Dense>

#include "crbm/error.hpp"

namespace crbm {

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
      for (std::int64_t d = 0; d < dim_; ++d)
        xty.col(d) += x * s.frames[static_cast<std::size_t>(t * dim_ + d)];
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
    for (std::int64_t c = 0; c < dim_; ++c)
      coef_[static_cast<std::size_t>(r * dim_ + c)] = coef(r, c);
}

AutoregressiveBaseline::AutoregressiveBaseline(int order, std::int64_t dim,
                                               std::vector<double> coefficients)
    : order_(order), dim_(dim), coef_(std::move(coefficients)) {
  if (order < 1 || dim < 1 || static_cast<std::int64_t>(coef_.size()) != (order * dim + 1) * dim) {
    throw InvalidArgument("AR baseline: " + std::to_string(coef_.size()) +
                          " coefficients for order " + std::to_string(order) + " and " +
                          std::to_string(dim) + " dims, need " +
                          std::to_string((order * dim + 1) * dim));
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
        v += coef_[static_cast<std::size_t>(j * dim_ + d)] *
             truth[static_cast<std::size_t>((t - order_) * dim_ + j)];
      }
      out[i * dim_ + d] = static_cast<float>(v);
    }
  }
  return out;
}

void initialise_autoregression(Model& model, const AutoregressiveBaseline& fit) {
  const std::int64_t d = model.visible_dim(), nd = model.order() * d;
  if (fit.order() != model.order() || fit.dim() != d) {
    throw InvalidArgument("initialise_autoregression: a fit of order " +
                          std::to_string(fit.order()) + " over " + std::to_string(fit.dim()) +
                          " dims for a model of order " + std::to_string(model.order()) + " over " +
                          std::to_string(d));
  }
  Parameter* a_dense = nullptr;
  Parameter* bias = nullptr;
  for (auto& p : model.parameters()) {
    if (p.name == "A" && p.value.rows() == nd && p.value.cols() == d) a_dense = &p;
    if (p.name == "a" && p.value.rows() == 1 && p.value.cols() == d) bias = &p;
  }
  if (!a_dense || !bias || model.visible_type() != VisibleType::kGaussian) {
    throw InvalidArgument(
        "initialise_autoregression: a " + model.type() +
        " without an unfactored autoregressive term (parameter A of " + std::to_string(nd) + "x" +
        std::to_string(d) + " and Gaussian visibles)" +
        (model.type() == "fcrbm" || model.type() == "factored-crbm"
             ? "; build the FCRBM with linear_autoregression (crbm train --linear-ar)"
             : ""));
  }
  const auto& c = fit.coefficients();  // (nd + 1) x d, the constant last
  const std::vector<float> weights(c.begin(), c.begin() + nd * d),
      constant(c.begin() + nd * d, c.end());
  Backend& be = model.backend();
  be.upload(a_dense->value, weights.data(), weights.size());
  be.upload(bias->value, constant.data(), constant.size());
}

}  // namespace crbm
