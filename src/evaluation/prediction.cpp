// The one-step prediction report: the model's predictions beside the previous-frame and AR(n)
// baselines, as `crbm predict` prints it.
#include <algorithm>
#include <limits>

#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"
#include "crbm/generation.hpp"

namespace crbm {

std::vector<HostSequence> with_model_labels(std::vector<HostSequence> sequences,
                                            const std::vector<std::string>& sequence_styles,
                                            const std::vector<std::string>& model_styles,
                                            std::int64_t label_dim) {
  if (label_dim == 0) {
    for (auto& s : sequences) {
      s.labels.clear();
      s.label_dim = 0;
    }
    return sequences;
  }
  if (sequence_styles.size() != sequences.size()) {
    throw InvalidArgument("this model needs style labels for the data (--labels, --style, ...)");
  }
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    const int style = style_index(model_styles, sequence_styles[i]);
    if (style >= label_dim)
      throw InvalidArgument("style '" + sequence_styles[i] + "' has no label of the model");
    HostSequence& s = sequences[i];
    s.label_dim = label_dim;
    s.labels.assign(static_cast<std::size_t>(s.rows * label_dim), 0.0f);
    for (std::int64_t f = 0; f < s.rows; ++f)
      s.labels[static_cast<std::size_t>(f * label_dim + style)] = 1.0f;
  }
  return sequences;
}

PredictionReport evaluate_prediction(ModelStack& model, const std::vector<HostSequence>& seqs,
                                     const PredictionOptions& options) {
  if (seqs.empty()) throw InvalidArgument("no data to predict");
  if (seqs.front().dim != model.frame_dim()) {
    throw InvalidArgument("the data has " + std::to_string(seqs.front().dim) + " dims, the model " +
                          std::to_string(model.frame_dim()));
  }
  if (seqs.front().label_dim != model.label_dim()) {
    throw InvalidArgument("the data has " + std::to_string(seqs.front().label_dim) +
                          " label values per frame, the model takes " +
                          std::to_string(model.label_dim()));
  }
  if (options.chains < 1)
    throw InvalidArgument("chains must be >= 1, got " + std::to_string(options.chains));
  Backend& be = model.layers().front()->backend();
  const SequenceData device = upload_sequences(be, seqs);
  const int n = model.history_frames();
  const auto frames = device.valid_frames(n);
  if (frames.empty())
    throw InvalidArgument("no frame of the data has the " + std::to_string(n) +
                          "-frame history the model needs");
  const auto truth = be.download(device.frames);
  const std::int64_t d = device.dim();
  Tensor out = be.alloc(static_cast<std::int64_t>(frames.size()), d);
  SamplerConfig sc = SamplerConfig::for_model(model.type);
  if (options.gibbs_steps >= 0) sc.gibbs_steps = options.gibbs_steps;
  const auto predict = [&](int gibbs, std::uint64_t seed) {
    SamplerConfig c = sc;
    c.gibbs_steps = gibbs;
    c.seed = seed;
    predict_frames(model.layers(), device, frames, c, out);
    return be.download(out);
  };
  PredictionReport report;
  report.frames = static_cast<std::int64_t>(frames.size());
  report.dims = d;
  auto& rows = report.rows;
  rows.push_back({"previous frame", score_predictions(previous_frame_predictions(truth, d, frames),
                                                      truth, d, frames)});
  // AR(n): fitted on the given training data; else the fit the model file stores; else each
  // sequence is predicted by an AR fitted on the other sequences (in-sample with one sequence).
  std::vector<float> ar_pred(frames.size() * static_cast<std::size_t>(d));
  std::string ar_name = "AR(" + std::to_string(n) + ") least squares, ";
  const std::int64_t per_output = n * d + 1;  // coefficients of one output dimension
  if (!options.ar_training.empty()) {
    ar_pred = AutoregressiveBaseline(options.ar_training, n).predict(truth, frames);
    ar_name += "fitted on --ar-data";
  } else if (!options.ar_coefficients.empty()) {
    ar_pred = AutoregressiveBaseline(n, d, options.ar_coefficients).predict(truth, frames);
    ar_name += "fitted on the training data";
  } else if (seqs.size() > 1) {
    std::int64_t fewest = -1;
    for (std::size_t i = 0; i < seqs.size(); ++i) {
      std::vector<HostSequence> others;
      for (std::size_t j = 0; j < seqs.size(); ++j)
        if (j != i) others.push_back(seqs[j]);
      std::vector<std::int32_t> mine;
      std::vector<std::size_t> where;
      for (std::size_t k = 0; k < frames.size(); ++k) {
        if (frames[k] >= device.starts[i] && frames[k] < device.starts[i] + device.lengths[i]) {
          mine.push_back(frames[k]);
          where.push_back(k);
        }
      }
      if (mine.empty()) continue;
      const AutoregressiveBaseline fit(others, n);
      fewest = fewest < 0 ? fit.samples() : std::min(fewest, fit.samples());
      const auto pr = fit.predict(truth, mine);
      for (std::size_t k = 0; k < mine.size(); ++k)
        std::copy(pr.begin() + static_cast<std::ptrdiff_t>(k * d),
                  pr.begin() + static_cast<std::ptrdiff_t>((k + 1) * d),
                  ar_pred.begin() + static_cast<std::ptrdiff_t>(where[k] * d));
    }
    ar_name += "leave one sequence out";
    if (fewest >= 0 && fewest < 10 * per_output) {
      ar_name += " (unreliable: " + std::to_string(fewest) + " frames for " +
                 std::to_string(per_output) + " coefficients; give --ar-data)";
    }
  } else {
    ar_pred = AutoregressiveBaseline(seqs, n).predict(truth, frames);
    ar_name += "in-sample (one sequence)";
  }
  rows.push_back({ar_name, score_predictions(ar_pred, truth, d, frames)});
  rows.push_back(
      {model.type + ", one mean-field step", score_predictions(predict(0, 1), truth, d, frames)});
  rows.push_back({model.type + ", one chain of " + std::to_string(sc.gibbs_steps) + " Gibbs steps",
                  score_predictions(predict(sc.gibbs_steps, 1), truth, d, frames)});
  std::vector<float> mean(frames.size() * static_cast<std::size_t>(d), 0.0f);
  for (int c = 0; c < options.chains; ++c) {
    const auto one = predict(sc.gibbs_steps, 100 + static_cast<std::uint64_t>(c));
    for (std::size_t i = 0; i < one.size(); ++i)
      mean[i] += one[i] / static_cast<float>(options.chains);
  }
  rows.push_back({model.type + ", mean of " + std::to_string(options.chains) + " chains",
                  score_predictions(mean, truth, d, frames)});
  if (model.layers().size() == 1 &&
      model.layers().front()->visible_type() == VisibleType::kGaussian) {
    predict_autoregressive_part(*model.layers().front(), device, frames, out);
    rows.push_back({model.type + ", hiddens off (h = 0): the dynamic biases alone",
                    score_predictions(be.download(out), truth, d, frames)});
    if (!options.training.empty()) {
      // The hiddens at their mean over the training frames: what the model predicts when its
      // hiddens say nothing about the frame, keeping their average contribution E[h] W^T.
      Model& top = *model.layers().front();
      const SequenceData train = upload_sequences(be, options.training);
      const auto train_frames = train.valid_frames(top.order());
      if (train_frames.empty()) throw InvalidArgument("no training frame has the model's history");
      predict_with_fixed_hiddens(top, device, frames,
                                 mean_hidden_activation(top, train, train_frames), out);
      rows.push_back({model.type + ", hiddens at their training mean",
                      score_predictions(be.download(out), truth, d, frames)});
    }
  }
  return report;
}

ValidationMonitor::ValidationMonitor(Model& model, const std::vector<HostSequence>& validation)
    : model_(model), best_score_(std::numeric_limits<double>::infinity()) {
  if (validation.empty()) throw InvalidArgument("no validation data");
  if (validation.front().dim != model.visible_dim() ||
      validation.front().label_dim != model.label_dim()) {
    throw InvalidArgument(
        "the validation data has " + std::to_string(validation.front().dim) + " dims and " +
        std::to_string(validation.front().label_dim) + " label values per frame; the model takes " +
        std::to_string(model.visible_dim()) + " and " + std::to_string(model.label_dim()));
  }
  Backend& be = model.backend();
  data_ = upload_sequences(be, validation);
  frames_ = data_.valid_frames(model.order());
  if (frames_.empty()) {
    throw InvalidArgument("no validation frame has the " + std::to_string(model.order()) +
                          "-frame history the model needs");
  }
  truth_ = be.download(data_.frames);
  out_ = be.alloc(static_cast<std::int64_t>(frames_.size()), model.visible_dim());
}

double ValidationMonitor::score() {
  SamplerConfig sc = SamplerConfig::for_model(model_.type());
  sc.gibbs_steps = 0;
  sc.seed = 1;
  predict_frames({&model_}, data_, frames_, sc, out_);
  return score_predictions(model_.backend().download(out_), truth_, model_.visible_dim(), frames_)
      .mean_sum_squared;
}

double ValidationMonitor::record(int epoch) {
  const double s = score();
  curve_.emplace_back(epoch, s);
  if (s < best_score_) {
    best_score_ = s;
    best_epoch_ = epoch;
    best_.clear();
    for (const auto& p : model_.parameters()) best_.push_back(model_.backend().download(p.value));
  }
  return s;
}

int ValidationMonitor::records_since_best() const {
  int since = 0;
  for (auto it = curve_.rbegin(); it != curve_.rend() && it->first != best_epoch_; ++it) ++since;
  return since;
}

void ValidationMonitor::restore_best() {
  if (best_epoch_ < 0)
    throw InvalidArgument("ValidationMonitor::restore_best: nothing recorded yet");
  auto& ps = model_.parameters();
  for (std::size_t i = 0; i < ps.size(); ++i)
    model_.backend().upload(ps[i].value, best_[i].data(), best_[i].size());
}

}  // namespace crbm
