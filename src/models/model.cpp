#include "crbm/model.hpp"

#include "crbm/error.hpp"
#include "crbm/text.hpp"

namespace crbm {

Model::Model(Backend& backend, std::int64_t visible_dim, std::int64_t hidden_dim, int order,
             std::int64_t label_dim, VisibleType visible_type)
    : backend_(&backend),
      visible_dim_(visible_dim),
      hidden_dim_(hidden_dim),
      order_(order),
      label_dim_(label_dim),
      visible_type_(visible_type) {}

Model::~Model() = default;

Parameter& Model::parameter(const std::string& name) {
  for (auto& p : parameters_) {
    if (p.name == name) return p;
  }
  throw InvalidArgument(type() + " has no parameter '" + name + "'; it has: " +
                        join_list(parameters_, ", ", [](const Parameter& p) { return p.name; }));
}

const Parameter& Model::parameter(const std::string& name) const {
  return const_cast<Model*>(this)->parameter(name);
}

std::int64_t Model::parameter_count() const {
  std::int64_t n = 0;
  for (const auto& p : parameters_) n += p.value.size();
  return n;
}

std::size_t Model::add_parameter(const std::string& name, std::int64_t rows, std::int64_t cols,
                                 float learning_rate, bool decay, const std::string& shared_as) {
  Parameter p;
  p.name = name;
  p.shared_as = shared_as;
  p.value = backend_->alloc(rows, cols);
  p.gradient = backend_->alloc(rows, cols);
  p.increment = backend_->alloc(rows, cols);
  backend_->fill(p.value, 0.0f);
  backend_->fill(p.gradient, 0.0f);
  backend_->fill(p.increment, 0.0f);
  p.learning_rate = learning_rate;
  p.decay = decay;
  parameters_.push_back(std::move(p));
  return parameters_.size() - 1;
}

void Model::gibbs_step(const Tensor& v, const Tensor& prob, const Tensor& sample, RandomDraw draw) {
  up(v, prob, sample, draw);
  down(sample, v);
}

void Model::gibbs_chain(const Tensor& v, const Tensor& prob, const Tensor& sample, int steps,
                        Rng& rng) {
  for (int s = 0; s < steps; ++s) gibbs_step(v, prob, sample, rng.next(sample.size()));
}

void Model::init_gaussian(Parameter& p, float mean, float stddev, Rng& rng) {
  backend_->gaussian(p.value, mean, stddev, rng.next(p.value.size()));
}

}  // namespace crbm
