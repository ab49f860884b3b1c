#include "crbm/error.hpp"
#include "crbm/generation.hpp"

namespace crbm {

SamplerConfig SamplerConfig::for_model(const std::string& type) {
  SamplerConfig c;
  if (type == "fcrbm" || type == "factored-crbm") {  // the FCRBM release's generation
    c.gibbs_steps = 100;
    c.init_noise = 0.05f;
  }
  return c;
}

Sampler::Sampler(std::vector<Model*> layers, std::int64_t streams, const SamplerConfig& config)
    : layers_(std::move(layers)), streams_(streams), config_(config), rng_(config.seed, 0) {
  if (layers_.empty()) throw InvalidArgument("Sampler: no model");
  if (streams < 1)
    throw InvalidArgument("Sampler: streams must be >= 1, got " + std::to_string(streams));
  if (config.gibbs_steps < 0 || !(config.init_noise >= 0)) {
    throw InvalidArgument("Sampler: gibbs_steps must be >= 0 and init_noise >= 0");
  }
  Backend& be = layers_.front()->backend();
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    Model& m = *layers_[l];
    if (&m.backend() != &be) throw InvalidArgument("Sampler: layers live on different backends");
    if (m.order() < 1) {
      throw InvalidArgument("Sampler: a " + m.type() +
                            " of order 0 has no history to generate from");
    }
    if (l + 1 < layers_.size()) {
      if (layers_[l + 1]->visible_dim() != m.hidden_dim()) {
        throw InvalidArgument("Sampler: layer " + std::to_string(l + 2) + " has " +
                              std::to_string(layers_[l + 1]->visible_dim()) +
                              " visible units for the " + std::to_string(m.hidden_dim()) +
                              " hiddens below it");
      }
      if (m.label_dim() != 0) throw InvalidArgument("Sampler: only the top layer may take labels");
    }
    history_frames_ += m.order();
    LayerState s;
    const std::int64_t width = m.order() * m.visible_dim();
    s.past[0] = be.alloc(streams, width);
    s.past[1] = be.alloc(streams, width);
    be.fill(s.past[0], 0.0f);
    s.visible = be.alloc(streams, m.visible_dim());
    std::vector<std::int32_t> rows;
    for (std::int64_t i = 0; i < streams; ++i) {
      rows.push_back(static_cast<std::int32_t>(i * m.order() + m.order() - 1));
    }
    s.last_row = gather_index(rows);
    layers_state_.push_back(std::move(s));
    m.reserve(streams);
  }
  h_prob_ = be.alloc(streams, layers_.back()->hidden_dim());
  h_sample_ = be.alloc(streams, layers_.back()->hidden_dim());
}

Tensor Sampler::gather_index(const std::vector<std::int32_t>& rows) {
  Backend& be = layers_.front()->backend();
  Tensor t = be.alloc(static_cast<std::int64_t>(rows.size()), 1, DType::kI32);
  be.upload(t, rows.data(), rows.size());
  return t;
}

void Sampler::set_history(const std::vector<float>& frames) {
  Backend& be = layers_.front()->backend();
  Tensor t = be.alloc(streams_, history_frames_ * frame_dim());
  if (static_cast<std::int64_t>(frames.size()) != t.size()) {
    throw InvalidArgument("Sampler::set_history: need " + std::to_string(t.size()) +
                          " values (streams x history frames x dim), got " +
                          std::to_string(frames.size()));
  }
  be.upload(t, frames.data(), frames.size());
  set_history(t);
}

void Sampler::set_history(const Tensor& frames) {
  Backend& be = layers_.front()->backend();
  if (frames.rows() != streams_ || frames.cols() != history_frames_ * frame_dim()) {
    throw InvalidArgument("Sampler::set_history: need " + std::to_string(streams_) + "x" +
                          std::to_string(history_frames_ * frame_dim()) + " (" +
                          std::to_string(history_frames_) + " frames per stream), got " +
                          frames.describe());
  }
  // Layer l sees a sequence of `len` frames per stream; its past is the last n of them, and its
  // hidden probabilities over frames n..len-1 are the sequence of the layer above.
  Tensor seq = frames.reshaped(streams_ * history_frames_, frame_dim());
  std::int64_t len = history_frames_;
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    Model& m = *layers_[l];
    const int n = m.order();
    std::vector<std::int32_t> rows;
    for (std::int64_t s = 0; s < streams_; ++s) {
      for (int k = 0; k < n; ++k) rows.push_back(static_cast<std::int32_t>(s * len + len - n + k));
    }
    be.gather_rows(seq, gather_index(rows),
                   layers_state_[l].past[current_].reshaped(streams_ * n, m.visible_dim()));
    if (l + 1 == layers_.size()) break;
    const std::int64_t count = len - n;
    std::vector<std::int32_t> times;
    for (std::int64_t s = 0; s < streams_; ++s) {
      for (std::int64_t t = n; t < len; ++t)
        times.push_back(static_cast<std::int32_t>(s * len + t));
    }
    const Tensor index = gather_index(times);
    const std::int64_t r = streams_ * count;
    Batch batch;
    batch.visible = be.alloc(r, m.visible_dim());
    batch.past = be.alloc(r, n * m.visible_dim());
    be.gather_rows(seq, index, batch.visible);
    be.gather_history(seq, index, n, batch.past);
    Tensor next = be.alloc(r, m.hidden_dim());
    m.reserve(r);
    m.condition(batch);
    m.up(batch.visible, next, Tensor(), RandomDraw{});
    seq = next;
    len = count;
  }
}

void Sampler::step(const Tensor& labels, const Tensor& frame) {
  Backend& be = layers_.front()->backend();
  const std::size_t top = layers_.size() - 1;
  Model& tm = *layers_[top];
  if (frame.rows() != streams_ || frame.cols() != frame_dim()) {
    throw InvalidArgument("Sampler::step: frame must be " + std::to_string(streams_) + "x" +
                          std::to_string(frame_dim()) + ", got " + frame.describe());
  }
  if (tm.label_dim() > 0 && (labels.rows() != streams_ || labels.cols() != tm.label_dim())) {
    throw InvalidArgument("Sampler::step: labels must be " + std::to_string(streams_) + "x" +
                          std::to_string(tm.label_dim()) + ", got " +
                          (labels.empty() ? std::string("none") : labels.describe()));
  }
  LayerState& ts = layers_state_[top];
  const Tensor& past = ts.past[current_];
  Batch batch{ts.visible, past, labels};
  tm.condition(batch);
  // Start at the previous frame (plus a little noise).
  be.gather_rows(past.reshaped(streams_ * tm.order(), tm.visible_dim()), ts.last_row, ts.visible);
  if (config_.gibbs_steps > 0 && config_.init_noise > 0) {
    be.add_gaussian(ts.visible, config_.init_noise, rng_.next(ts.visible.size()));
  }
  tm.gibbs_chain(ts.visible, h_prob_, h_sample_, config_.gibbs_steps, rng_);
  tm.up(ts.visible, h_prob_, Tensor(), RandomDraw{});  // final mean-field step
  tm.down(h_prob_, ts.visible);
  // Deterministic top-down pass through the lower layers.
  for (std::size_t l = top; l-- > 0;) {
    LayerState& s = layers_state_[l];
    Batch lower{s.visible, s.past[current_], Tensor()};
    layers_[l]->condition(lower);
    layers_[l]->down(layers_state_[l + 1].visible, s.visible);
  }
  be.copy(layers_state_[0].visible, frame);
  for (auto& s : layers_state_) be.shift_history(s.past[current_], s.visible, s.past[1 - current_]);
  current_ = 1 - current_;
}

void Sampler::generate(std::int64_t count, const Tensor& label_schedule, const Tensor& out) {
  const std::int64_t l = label_dim();
  if (count < 1 || out.rows() != count || out.cols() != streams_ * frame_dim()) {
    throw InvalidArgument("Sampler::generate: out must be " + std::to_string(count) + "x" +
                          std::to_string(streams_ * frame_dim()) + " for " + std::to_string(count) +
                          " frames (count must be >= 1), got " + out.describe());
  }
  if (l > 0 && (label_schedule.rows() != count || label_schedule.cols() != streams_ * l)) {
    throw InvalidArgument(
        "Sampler::generate: the label schedule must be " + std::to_string(count) + "x" +
        std::to_string(streams_ * l) + ", got " +
        (label_schedule.empty() ? std::string("none") : label_schedule.describe()));
  }
  for (std::int64_t t = 0; t < count; ++t) {
    const Tensor labels = l > 0 ? label_schedule.row(t).reshaped(streams_, l) : Tensor();
    step(labels, out.row(t).reshaped(streams_, frame_dim()));
  }
}

namespace {

// The inputs of a one-step prediction of `frames`: each frame's n-frame history (count x n*D,
// oldest first) and, when label_dim > 0, its labels (count x L). `who` names the caller in errors.
Batch gather_prediction_inputs(Backend& be, const SequenceData& data,
                               const std::vector<std::int32_t>& frames, int n,
                               std::int64_t label_dim, const char* who) {
  if (frames.empty()) throw InvalidArgument(std::string(who) + ": nothing to predict");
  for (auto f : frames) {
    if (f < n || f >= data.total_frames()) {
      throw InvalidArgument(std::string(who) + ": frame " + std::to_string(f) + " has no " +
                            std::to_string(n) + "-frame history");
    }
  }
  const auto m = static_cast<std::int64_t>(frames.size());
  Tensor index = be.alloc(m, 1, DType::kI32);
  be.upload(index, frames.data(), frames.size());
  Batch in;
  in.past = be.alloc(m, n * data.dim());
  be.gather_history(data.frames, index, n, in.past);
  if (label_dim > 0) {
    in.labels = be.alloc(m, label_dim);
    be.gather_rows(data.labels, index, in.labels);
  }
  return in;
}

}  // namespace

void predict_frames(std::vector<Model*> layers, const SequenceData& data,
                    const std::vector<std::int32_t>& frames, const SamplerConfig& config,
                    const Tensor& out) {
  if (layers.empty() || frames.empty()) throw InvalidArgument("predict_frames: nothing to predict");
  Sampler sampler(layers, static_cast<std::int64_t>(frames.size()), config);
  const Batch in =
      gather_prediction_inputs(layers.front()->backend(), data, frames, sampler.history_frames(),
                               sampler.label_dim(), "predict_frames");
  sampler.set_history(in.past);
  sampler.step(in.labels, out);
}

void predict_with_fixed_hiddens(Model& model, const SequenceData& data,
                                const std::vector<std::int32_t>& frames,
                                const std::vector<float>& hidden, const Tensor& out) {
  if (model.order() < 1 || model.visible_type() != VisibleType::kGaussian) {
    throw InvalidArgument(
        "predict_with_fixed_hiddens: needs a model with a past (order >= 1) "
        "and Gaussian visibles, got a " +
        model.type());
  }
  const auto m = static_cast<std::int64_t>(frames.size());
  if (out.rows() != m || out.cols() != model.visible_dim()) {
    throw InvalidArgument("predict_with_fixed_hiddens: out must be " + std::to_string(m) + "x" +
                          std::to_string(model.visible_dim()) + ", got " + out.describe());
  }
  if (static_cast<std::int64_t>(hidden.size()) != model.hidden_dim()) {
    throw InvalidArgument("predict_with_fixed_hiddens: " + std::to_string(hidden.size()) +
                          " hidden values for " + std::to_string(model.hidden_dim()) +
                          " hidden units");
  }
  Backend& be = model.backend();
  Batch batch = gather_prediction_inputs(be, data, frames, model.order(), model.label_dim(),
                                         "predict_with_fixed_hiddens");
  batch.visible = out;  // not read by condition(); its shape gives the batch size
  std::vector<float> rows(static_cast<std::size_t>(m) * hidden.size());
  for (std::int64_t r = 0; r < m; ++r)
    std::copy(hidden.begin(), hidden.end(), rows.begin() + r * model.hidden_dim());
  Tensor fixed = be.alloc(m, model.hidden_dim());
  be.upload(fixed, rows.data(), rows.size());
  model.reserve(m);
  model.condition(batch);
  model.down(fixed, out);
}

void predict_autoregressive_part(Model& model, const SequenceData& data,
                                 const std::vector<std::int32_t>& frames, const Tensor& out) {
  predict_with_fixed_hiddens(model, data, frames,
                             std::vector<float>(static_cast<std::size_t>(model.hidden_dim()), 0.0f),
                             out);
}

std::vector<float> mean_hidden_activation(Model& model, const SequenceData& data,
                                          const std::vector<std::int32_t>& frames) {
  Backend& be = model.backend();
  const auto m = static_cast<std::int64_t>(frames.size());
  Batch batch = gather_prediction_inputs(be, data, frames, model.order(), model.label_dim(),
                                         "mean_hidden_activation");
  Tensor index = be.alloc(m, 1, DType::kI32);
  be.upload(index, frames.data(), frames.size());
  batch.visible = be.alloc(m, model.visible_dim());
  be.gather_rows(data.frames, index, batch.visible);
  Tensor prob = be.alloc(m, model.hidden_dim()), sums = be.alloc(1, model.hidden_dim());
  model.reserve(m);
  model.condition(batch);
  model.up(batch.visible, prob, Tensor(), RandomDraw{});
  be.column_sums(prob, sums);
  std::vector<float> mean = be.download(sums);
  for (auto& v : mean) v /= static_cast<float>(m);
  return mean;
}

}  // namespace crbm
