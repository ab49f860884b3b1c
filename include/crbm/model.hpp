// Model: what every model in crbm (RBM, CRBM, FCRBM, the layers of a conditional DBN) offers the
// one trainer and the one sampler.
//
// A model is a conditional energy model over a visible frame v (D) and binary hiddens h (H),
// given a past window p = [v(t-n) ... v(t-1)] (n*D) and labels y (L), with parameters stored as
// named tensors on a backend. Every step runs on the device; none of these calls waits for it.
//
//   condition(batch)         per-batch quantities that do not depend on v or h (dynamic biases,
//                            style gating); call before up / down / statistics for that batch
//   up(v, prob, sample)      prob = p(h = 1 | v, past, labels); sample ~ prob when given
//   down(h, mean)            mean = E[v | h, past, labels]
//   statistics(v, h, scale)  gradient += scale * (sufficient statistics of (v, h)); CD-k is
//                            data statistics (scale +1/B) plus model statistics (scale -1/B)
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "crbm/backend.hpp"
#include "crbm/export.hpp"

namespace crbm {

/// One learnable tensor: its value, the gradient the last statistics() calls accumulated, the
/// momentum increment, and how the trainer updates it.
struct Parameter {
  std::string name;       ///< "W", "A", "Wz", ...; shared weights appear once
  std::string shared_as;  ///< for shared weights, the names it stands for ("Wz = Az = Bz")
  Tensor value;
  Tensor gradient;
  Tensor increment;
  float learning_rate =
      0;              ///< per-group rate (the reference defaults, docs/models.md), overridable
  bool decay = true;  ///< weight decay applies (weights), or not (biases)
};

/// A minibatch: device tensors with B rows (past and labels empty where the model has none).
struct Batch {
  Tensor visible;  ///< B x D
  Tensor past;     ///< B x (n * D)
  Tensor labels;   ///< B x L
  /// Optional, host-side: where runs of rows with equal label vectors begin (ascending, the
  /// first 0), when the rows are ordered so (Trainer does it for models whose
  /// groups_rows_by_label() is true). Group i is rows [label_groups[i], label_groups[i + 1]),
  /// the last up to size(). Empty: nothing is known. A model trusts it (checking the labels
  /// would need a download): rows of one group with other labels give wrong results.
  std::vector<std::int64_t> label_groups = {};
  /// Optional: how many up() and down() calls will follow condition() for this batch (a CD-k
  /// step: 2 k + 1); 0: unknown. With label_groups, a model may rearrange its weights per group
  /// when that costs less over those passes.
  int passes = 0;
  std::int64_t size() const { return visible.rows(); }
};

/// The kind of visible units.
enum class VisibleType { kGaussian, kBinary };

class CRBM_API Model {
 public:
  virtual ~Model();
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  /// "rbm", "crbm", "fcrbm".
  virtual std::string type() const = 0;
  Backend& backend() const { return *backend_; }
  std::int64_t visible_dim() const { return visible_dim_; }
  std::int64_t hidden_dim() const { return hidden_dim_; }
  /// History length n (0 for an RBM).
  int order() const { return order_; }
  /// Label inputs L (0 for models without labels).
  std::int64_t label_dim() const { return label_dim_; }
  VisibleType visible_type() const { return visible_type_; }

  std::vector<Parameter>& parameters() { return parameters_; }
  const std::vector<Parameter>& parameters() const { return parameters_; }
  /// The parameter called `name` (throws InvalidArgument listing the names).
  Parameter& parameter(const std::string& name);
  const Parameter& parameter(const std::string& name) const;
  /// Number of learnable scalars (shared weights counted once).
  std::int64_t parameter_count() const;
  /// Hyperparameters as text, for model files and reports.
  virtual std::map<std::string, std::string> hyperparameters() const = 0;

  /// Makes workspaces for batches of up to `rows` rows (once; no allocation afterwards).
  virtual void reserve(std::int64_t rows) = 0;
  /// Whether CD's data statistics use the sampled hiddens (CRBM demo) or their probabilities
  /// (FCRBM release).
  virtual bool positive_phase_uses_samples() const = 0;

  /// Per-batch conditioning: dynamic biases a^ = a + (past terms), b^ = b + (past terms), style
  /// features. Must precede up / down / statistics for the same batch.
  virtual void condition(const Batch& batch) = 0;
  /// Whether the model runs faster when a batch's rows come in runs of equal label vectors
  /// (Batch::label_groups); the trainer then orders each minibatch's rows so.
  virtual bool groups_rows_by_label() const { return false; }
  /// prob = p(h = 1 | v, condition); if `sample` is not empty, sample ~ Bernoulli(prob) with
  /// `draw`.
  virtual void up(const Tensor& v, const Tensor& prob, const Tensor& sample, RandomDraw draw) = 0;
  /// mean = E[v | h, condition]: a^ + (h terms) for Gaussian, sigma(...) for binary visibles.
  virtual void down(const Tensor& h, const Tensor& mean) = 0;
  /// One Gibbs step in place, the inner loop of generation: sample ~ p(h | v, condition) with
  /// probabilities prob, then v = E[v | sample, condition]. The same as up(v, prob, sample, draw)
  /// then down(sample, v); models override it with Backend::gibbs_hidden (fewer launches).
  virtual void gibbs_step(const Tensor& v, const Tensor& prob, const Tensor& sample,
                          RandomDraw draw);
  /// `steps` Gibbs steps in place from v, each drawing rng.next(sample.size()): what generation
  /// runs per frame. The default calls gibbs_step `steps` times; a model may first rearrange its
  /// weights for the conditioned batch when that costs less over the whole chain (the same
  /// distribution, rounded differently).
  virtual void gibbs_chain(const Tensor& v, const Tensor& prob, const Tensor& sample, int steps,
                           Rng& rng);
  /// Adds scale * statistics(v, h) to every parameter's gradient; `accumulate` false first
  /// overwrites. With h the hidden probabilities this is -dF/dtheta of the free energy.
  virtual void statistics(const Tensor& v, const Tensor& h, float scale, bool accumulate) = 0;
  /// out(i, 0) = free energy F(v_i | condition), the hiddens summed out:
  ///   Gaussian: 0.5 |v - a^|^2 - sum_j softplus(x_j),  binary: -v.a^ - sum_j softplus(x_j),
  /// x = the hidden input. out is B x 1.
  virtual void free_energy(const Tensor& v, const Tensor& out) = 0;

 protected:
  Model(Backend& backend, std::int64_t visible_dim, std::int64_t hidden_dim, int order,
        std::int64_t label_dim, VisibleType visible_type);
  /// Adds a parameter (rows x cols) with zero gradient and increment; returns its index.
  std::size_t add_parameter(const std::string& name, std::int64_t rows, std::int64_t cols,
                            float learning_rate, bool decay, const std::string& shared_as = "");
  /// value = mean + stddev * N(0, 1) from the model's initialisation stream.
  void init_gaussian(Parameter& p, float mean, float stddev, Rng& rng);
  /// The workspace rows currently reserved.
  std::int64_t reserved_rows_ = 0;

 private:
  Backend* backend_;
  std::int64_t visible_dim_;
  std::int64_t hidden_dim_;
  int order_;
  std::int64_t label_dim_;
  VisibleType visible_type_;
  std::vector<Parameter> parameters_;
};

}  // namespace crbm
