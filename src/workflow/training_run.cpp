#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "crbm/autoregression.hpp"
#include "crbm/error.hpp"
#include "crbm/generation.hpp"
#include "crbm/io.hpp"
#include "crbm/rng.hpp"
#include "crbm/text.hpp"
#include "crbm/workflow.hpp"

namespace crbm {

struct TrainingRun::Impl {
  Backend& backend;
  TrainingRunOptions options;
  ModelBundle bundle;
  std::vector<HostSequence> sequences;  // as trained on (labels dropped for unlabelled types)
  std::optional<AutoregressiveBaseline> ar_fit;
  SequenceData device;
  std::unique_ptr<Trainer> trainer;
  std::unique_ptr<DbnTrainer> dbn_trainer;
  std::unique_ptr<ValidationMonitor> monitor;
  std::chrono::steady_clock::time_point start;
  bool started = false, stopped = false, spent = false;
  int last_epoch = 0;  // epochs of the last trained layer
  // The last epoch's EpochReport::averaged_steps: nonzero when the model (a DBN: its last layer)
  // now holds the running mean of its parameters.
  std::int64_t averaged_steps = 0;
  // The epochs from which the rate was halved after a divergence ("E", for a DBN "layer:E"), for
  // the model's info.
  std::vector<std::string> rate_halved_at;
  // With TrainingRunOptions::rollout_levels: the root's level dimensions the rollouts shift.
  std::vector<int> rollout_dims;

  explicit Impl(Backend& be) : backend(be) {}
  void check_usable() const {
    if (spent)
      throw InvalidArgument("this training run is finished: finish() has returned its model");
  }
};

namespace {

ModelBundle fresh_model(Backend& be, const TrainingRunOptions& o, std::int64_t dim,
                        std::int64_t labels) {
  if (model_type_takes_labels(o.type) && labels == 0) {
    throw InvalidArgument(
        "a " + o.type +
        " needs style labels and the data has none: label the takes (a labels.csv, "
        "a label pattern or given styles), or train a crbm or factored-crbm");
  }
  Hyperparameters h = o.hyperparameters;
  if (!h.count("visible")) h["visible"] = std::to_string(dim);
  if (!h.count("seed")) h["seed"] = std::to_string(o.config.seed);
  if (model_type_takes_labels(o.type) && !h.count("labels")) h["labels"] = std::to_string(labels);
  ModelBundle b;
  static_cast<ModelStack&>(b) = make_model(be, o.type, h);
  if (b.frame_dim() != dim) {
    throw InvalidArgument("the model has " + std::to_string(b.frame_dim()) +
                          " visible units and the data " + std::to_string(dim) + " dimensions");
  }
  return b;
}

// A noise stddev for some of the body root's features (TrainingRunOptions::root_past_noise and
// root_level_noise): checked, then one value per frame dimension, `elsewhere` on the others.
std::vector<float> root_noise_per_dim(const std::string& what, float value,
                                      const std::vector<int>& dims, std::int64_t frame_dim,
                                      float elsewhere, bool motion) {
  if (!std::isfinite(value) || !(value >= 0))
    throw InvalidArgument("the root's " + what + " must be finite and >= 0, got " +
                          std::to_string(value));
  if (!motion)
    throw InvalidArgument("the root's " + what +
                          " needs BVH motion (a body root), not feature files");
  std::vector<float> per_dim(static_cast<std::size_t>(frame_dim), elsewhere);
  for (int d : dims) per_dim[static_cast<std::size_t>(d)] = value;
  return per_dim;
}

std::string shortest_text(float value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

}  // namespace

RolloutOffsets rollout_offsets(Model& model, const SequenceData& data, const std::vector<int>& dims,
                               int frames, std::int64_t count, const SamplerConfig& config,
                               float clip, std::uint64_t seed) {
  const int n = model.order();
  const std::int64_t d = data.dim();
  if (n < 1) throw InvalidArgument("rollouts need a model with history (order >= 1)");
  if (frames < 1) throw InvalidArgument("rollouts need a length of at least 1 frame");
  if (count < 1) throw InvalidArgument("rollouts need a count of at least 1");
  if (!(clip > 0) || !std::isfinite(clip))
    throw InvalidArgument("the rollouts' clip must be positive and finite");
  if (d != model.visible_dim())
    throw InvalidArgument("rollouts: the data has " + std::to_string(d) + " dimensions, the " +
                          model.type() + " " + std::to_string(model.visible_dim()));
  for (std::size_t j = 0; j < dims.size(); ++j) {
    if (dims[j] < 0 || dims[j] >= d || (j > 0 && dims[j] <= dims[j - 1]))
      throw InvalidArgument("rollouts: dimension " + std::to_string(dims[j]) +
                            " is out of range or order");
  }
  std::vector<std::int32_t> room;  // starts with a history and `frames` frames after them
  for (std::size_t q = 0; q < data.starts.size(); ++q) {
    const std::int64_t last = data.starts[q] + data.lengths[q] - 1 - frames;
    for (std::int64_t t = data.starts[q] + n; t <= last; ++t)
      room.push_back(static_cast<std::int32_t>(t));
  }
  if (room.empty()) {
    throw InvalidArgument("rollouts of " + std::to_string(frames) +
                          " frames: no sequence has room for them after a " + std::to_string(n) +
                          "-frame history");
  }
  RolloutOffsets out;
  std::vector<std::int32_t> start(static_cast<std::size_t>(count));
  std::uint64_t state = seed;
  for (auto& t : start) t = room[static_cast<std::size_t>(splitmix64(state) % room.size())];
  out.frames.resize(start.size());
  for (std::size_t i = 0; i < start.size(); ++i) out.frames[i] = start[i] + frames;
  Backend& be = model.backend();
  Tensor index = be.alloc(count, 1, DType::kI32);
  be.upload(index, start.data(), start.size());
  Tensor history = be.alloc(count, n * d);
  be.gather_history(data.frames, index, n, history);
  Sampler sampler(model, count, config);
  sampler.set_history(history);
  Tensor frame = be.alloc(count, d), labels;
  if (model.label_dim() > 0) labels = be.alloc(count, model.label_dim());
  std::vector<std::int32_t> at = start;
  for (int k = 0; k < frames; ++k) {  // each generated frame with the data's labels there
    if (!labels.empty()) {
      be.upload(index, at.data(), at.size());
      be.gather_rows(data.labels, index, labels);
    }
    sampler.step(labels, frame);
    for (auto& t : at) ++t;
  }
  // The rollout's last n frames against the true ones before the frame it leads to.
  be.upload(index, out.frames.data(), out.frames.size());
  be.gather_history(data.frames, index, n, history);
  const std::vector<float> rolled = be.download(sampler.history());
  const std::vector<float> truth = be.download(history);
  out.offsets.resize(start.size() * dims.size());
  const std::int64_t w = n * d;
  for (std::int64_t i = 0; i < count; ++i) {
    for (std::size_t j = 0; j < dims.size(); ++j) {
      double sum = 0;
      for (int f = 0; f < n; ++f) {
        const auto at_f = static_cast<std::size_t>(i * w + f * d + dims[j]);
        sum += static_cast<double>(rolled[at_f]) - static_cast<double>(truth[at_f]);
      }
      double mean = sum / n;
      if (!std::isfinite(mean)) mean = 0;
      out.offsets[static_cast<std::size_t>(i) * dims.size() + j] =
          static_cast<float>(std::max(-double(clip), std::min(double(clip), mean)));
    }
  }
  return out;
}

TrainingRunOptions TrainingRunOptions::for_model(const std::string& type) {
  TrainingRunOptions o;
  o.type = type;
  o.config = TrainingConfig::for_model(type);
  return o;
}

TrainingRunOptions TrainingRunOptions::quick_fcrbm(int epochs) {
  TrainingRunOptions o = for_model("fcrbm");
  o.hyperparameters = {{"hidden", "150"},
                       {"order", "6"},
                       {"factors", "60"},
                       {"style_features", "20"},
                       {"init_scale", "0.1"}};
  o.config.epochs = epochs;
  o.config.cd_steps = 3;
  o.config.batch_size = 50;
  o.config.seed = 1;
  return o;
}

TrainingRun::TrainingRun(Backend& be, const TrainingData& data, TrainingRunOptions o)
    : impl_(std::make_unique<Impl>(be)) {
  Impl& m = *impl_;
  if (data.sequences.empty())
    throw InvalidArgument("no training data: the data holds no sequences");
  o.config.validate();
  if (o.checkpoint_every < 0) throw InvalidArgument("checkpoint_every must be >= 0");
  if (o.checkpoint_every > 0 && o.checkpoint.empty())
    throw InvalidArgument("checkpoint_every needs a checkpoint file");
  if (o.validate_every < 1) throw InvalidArgument("validate_every must be >= 1");
  if (o.patience < 0) throw InvalidArgument("patience must be >= 0");
  if ((o.early_stop || o.patience > 0) && !o.validation) {
    throw InvalidArgument("early stopping and patience need held-out data: give validation data");
  }
  SafetensorsFile resume_file;
  if (!o.resume.empty()) {
    if (o.ar_init_least_squares)
      throw InvalidArgument("the least-squares start applies to a new model, not to a resumed one");
    resume_file = read_safetensors(o.resume);
    m.bundle = bundle_from_safetensors(be, resume_file, o.resume);
    if (m.bundle.type != o.type) {
      throw InvalidArgument(o.resume + " holds a " + m.bundle.type + ", not a " + o.type);
    }
    if (m.bundle.frame_dim() != data.sequences.front().dim) {
      throw InvalidArgument(o.resume + " has " + std::to_string(m.bundle.frame_dim()) +
                            " visible units and the data " +
                            std::to_string(data.sequences.front().dim) + " dimensions");
    }
    // The blends change the rows of every epoch: a resumed run continues on the rows it ran on.
    const auto blended = m.bundle.info.find("blend_takes");
    if (blended != m.bundle.info.end() && !o.blend_takes) {
      throw InvalidArgument(o.resume + " was trained with blended takes (" + blended->second +
                            "): resume with blended takes too");
    }
    if (blended == m.bundle.info.end() && o.blend_takes) {
      throw InvalidArgument(o.resume + " was trained without blended takes: resume without them");
    }
  } else {
    m.bundle = fresh_model(be, o, data.sequences.front().dim,
                           static_cast<std::int64_t>(data.styles.size()));
  }
  ModelBundle& b = m.bundle;
  if (b.dbn && (!o.resume.empty() || o.checkpoint_every > 0 || !o.checkpoint.empty())) {
    throw InvalidArgument(
        "checkpoints and resuming are not supported for cdbn (train a crbm or fcrbm)");
  }
  if (b.dbn && o.validation)
    throw InvalidArgument("validation is not supported for cdbn (train a crbm or fcrbm)");
  b.styles = data.styles;
  b.has_pipeline = data.motion;
  if (data.motion) {
    b.pipeline = data.dataset.pipeline;
    char ft[32];
    std::snprintf(ft, sizeof ft, "%.17g", data.dataset.takes.front().motion.frame_time);
    b.info["frame_time"] = ft;
    if (b.pipeline.children_in_heading_frame()) b.info["root_children"] = "heading";
    if (b.pipeline.root_velocity() != RootVelocity::kRoot)
      b.info["root_velocity"] = root_velocity_name(b.pipeline.root_velocity());
    if (b.pipeline.feature_scale() != FeatureScale::kUnit)
      b.info["feature_scale"] = feature_scale_name(b.pipeline.feature_scale());
    if (data.dataset.smooth_seconds > 0) {
      std::ostringstream sigma;
      sigma << data.dataset.smooth_seconds;
      b.info["smooth_data"] = sigma.str();
    }
  }
  b.info["data"] = std::to_string(data.sequences.size()) + " sequences";
  m.sequences = data.sequences;
  if (b.label_dim() == 0) {
    for (auto& s : m.sequences) {  // crbm and cdbn take no labels (styles still pick seeds)
      s.labels.clear();
      s.label_dim = 0;
    }
  } else if (b.label_dim() != static_cast<std::int64_t>(data.styles.size())) {
    throw InvalidArgument("the model takes " + std::to_string(b.label_dim()) +
                          " labels and the data has " + std::to_string(data.styles.size()) +
                          " styles");
  }
  // The AR(n) fit of the data: stored in the model file (`crbm predict` scores against it) and,
  // with the least-squares start, where the unfactored autoregressive weights begin.
  m.ar_fit.emplace(m.sequences, b.history_frames());
  if (o.ar_init_least_squares) {
    if (b.dbn)
      throw InvalidArgument(
          "the least-squares start is for crbm, style-crbm, gated-crbm and fcrbm with "
          "linear_autoregression");
    initialise_autoregression(*b.model, *m.ar_fit);
  }
  // Seed histories now, so that checkpoints can generate too.
  b.seeds = seed_histories(data.sequences, data.sequence_styles(), b.history_frames());
  // The frames CD trains on (empty: every frame with a full history): the takes', with rarer
  // styles repeated, then the blends of two styles' takes, once each, after them.
  std::vector<std::int32_t> train_frames;
  if (!b.dbn && !data.styles.empty() && o.balance && data.motion)
    train_frames = data.dataset.balanced_frames(m.sequences, b.model->order());
  if (o.blend_takes) {
    std::vector<HostSequence> blends = data.blends();  // refuses feature files
    if (b.dbn || b.label_dim() == 0) {
      throw InvalidArgument(
          "blended takes need a model with style labels (fcrbm, style-crbm, "
          "gated-crbm), not " +
          o.type);
    }
    const int order = b.model->order();
    std::int64_t start = 0, frames = 0, count = 0;
    // A sequence's frames with a full history, at `start` in the concatenation.
    const auto add_frames = [&](const HostSequence& s) {
      for (std::int64_t t = order; t < s.rows; ++t)
        train_frames.push_back(static_cast<std::int32_t>(start + t));
      start += s.rows;
    };
    if (train_frames.empty()) {  // the takes' frames once, as an empty list would say
      for (const auto& s : m.sequences) add_frames(s);
    } else {
      for (const auto& s : m.sequences) start += s.rows;
    }
    for (HostSequence& s : blends) {
      if (s.rows <= order) continue;  // no frame with a full history
      add_frames(s);
      frames += s.rows;
      ++count;
      m.sequences.push_back(std::move(s));
    }
    if (count == 0) {
      throw InvalidArgument(
          "blended takes: no pair of styles has takes with a gait cycle in common longer than "
          "the model's history");
    }
    b.info["blend_takes"] =
        std::to_string(count) + " sequences, " + std::to_string(frames) + " frames";
  }
  m.device = upload_sequences(be, m.sequences);
  if (o.validation) {
    const TrainingData& v = *o.validation;
    if (v.motion != data.motion) {
      throw InvalidArgument(
          data.motion ? "the validation data must be BVH motion, as the training data is"
                      : "the validation data must be feature files, as the training data is");
    }
    m.monitor = std::make_unique<ValidationMonitor>(
        *b.model, with_model_labels(v.sequences, v.sequence_styles(), b.styles, b.label_dim()));
  }
  b.info["past_noise"] = shortest_text(o.config.past_noise);  // what the model was trained with
  if (o.root_past_noise) {
    o.config.past_noise_per_dim =
        root_noise_per_dim("past noise", *o.root_past_noise, b.pipeline.root_dims(), b.frame_dim(),
                           o.config.past_noise, data.motion);
    b.info["root_past_noise"] = shortest_text(*o.root_past_noise);
  }
  if (o.root_level_noise) {
    o.config.past_offset_noise_per_dim =
        root_noise_per_dim("level noise", *o.root_level_noise, b.pipeline.root_level_dims(),
                           b.frame_dim(), 0.0f, data.motion);
    b.info["root_level_noise"] = shortest_text(*o.root_level_noise);
  }
  TrainingRunOptions::RolloutLevels& r = o.rollout_levels;
  if (r.frames < 0) throw InvalidArgument("rollout levels: the length must be >= 0 frames");
  if (r.every == 0) r.every = std::max(1, o.config.epochs / 20);
  if (r.from == -1) r.from = o.config.epochs / 5;
  if (r.frames > 0) {
    if (b.dbn) throw InvalidArgument("rollout levels are not supported for cdbn");
    if (!data.motion)
      throw InvalidArgument("rollout levels need BVH motion (a body root), not feature files");
    if (b.model->order() < 1) throw InvalidArgument("rollout levels need a model with history");
    if (!(r.fraction > 0) || !std::isfinite(r.fraction))
      throw InvalidArgument("rollout levels: the fraction must be positive");
    if (r.every < 1)
      throw InvalidArgument("rollout levels: every must be >= 1 epoch (0: the default)");
    if (r.from < 0) throw InvalidArgument("rollout levels: from must be >= 0 (-1: the default)");
    if (r.gibbs_steps < 0) throw InvalidArgument("rollout levels: gibbs steps must be >= 0");
    if (!(r.clip > 0) || !std::isfinite(r.clip))
      throw InvalidArgument("rollout levels: the clip must be positive and finite");
    m.rollout_dims = b.pipeline.root_level_dims();
    if (m.rollout_dims.empty())
      throw InvalidArgument("rollout levels: the features keep none of the root's levels");
    std::ostringstream text;
    text << r.frames << " frames, " << r.fraction << " of the rows, every " << r.every
         << " epochs from epoch " << r.from + 1;
    b.info["rollout_levels"] = text.str();
  }
  if (b.dbn) {
    m.dbn_trainer = std::make_unique<DbnTrainer>(*b.dbn, m.device, o.config);
  } else {
    std::vector<std::int32_t> frames = std::move(train_frames);
    m.trainer = std::make_unique<Trainer>(*b.model, m.device, o.config, frames);
    if (!o.resume.empty()) {
      try {
        m.trainer->restore(get_training_state(resume_file, o.resume));
      } catch (const InvalidArgument& e) {
        throw FormatError(e.what(), o.resume, 0);
      }
      for (int e : m.trainer->rate_halved_at()) m.rate_halved_at.push_back(std::to_string(e));
    }
  }
  o.validation = nullptr;  // read above only
  m.options = std::move(o);
}

TrainingRun::~TrainingRun() = default;

const TrainingRunOptions& TrainingRun::options() const { return impl_->options; }

int TrainingRun::epoch() const {
  const Impl& m = *impl_;
  if (m.trainer) return m.trainer->epoch();
  return m.last_epoch;
}

int TrainingRun::epochs() const { return impl_->options.config.epochs; }

bool TrainingRun::finished() const {
  const Impl& m = *impl_;
  if (m.stopped) return true;
  if (m.trainer) return m.trainer->epoch() >= m.options.config.epochs;
  return !m.dbn_trainer || m.dbn_trainer->finished();
}

RunEpoch TrainingRun::train_epoch() {
  Impl& m = *impl_;
  m.check_usable();
  if (finished())
    throw InvalidArgument("this training run has had its " + std::to_string(epochs()) + " epochs");
  if (!m.started) {
    m.start = std::chrono::steady_clock::now();
    m.started = true;
  }
  RunEpoch out;
  if (m.dbn_trainer) {
    out.layer = m.dbn_trainer->layer();
    out.stage = "layer " + std::to_string(out.layer + 1);
    out.report = m.dbn_trainer->train_epoch();
  } else {
    out.stage = m.bundle.type;
    const TrainingRunOptions::RolloutLevels& r = m.options.rollout_levels;
    const int e = m.trainer->epoch();
    if (r.frames > 0 && e >= r.from && (e - r.from) % r.every == 0) {
      // The model's own rollouts now, from its current parameters; a resumed run gets the same
      // (the rows between refreshes come back with the training state).
      SamplerConfig sampler = SamplerConfig::for_model(m.bundle.type);
      sampler.gibbs_steps = r.gibbs_steps;
      sampler.seed = m.options.config.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(e);
      const auto count = std::max<std::int64_t>(
          1, static_cast<std::int64_t>(
                 std::llround(r.fraction * static_cast<double>(m.trainer->frames().size()))));
      RolloutOffsets rows = rollout_offsets(*m.bundle.model, m.device, m.rollout_dims, r.frames,
                                            count, sampler, r.clip, sampler.seed);
      m.trainer->set_extra_rows(std::move(rows.frames), m.rollout_dims, std::move(rows.offsets));
    }
    out.report = m.trainer->train_epoch();
  }
  m.last_epoch = out.report.epoch;
  m.averaged_steps = out.report.averaged_steps;
  for (int i = 0; i < out.report.repeats; ++i) {  // within one epoch they go back alike
    m.rate_halved_at.push_back((m.dbn_trainer ? std::to_string(out.layer + 1) + ":" : "") +
                               std::to_string(out.report.repeated_from));
  }
  out.report.elapsed_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - m.start).count();
  const TrainingRunOptions& o = m.options;
  const EpochReport& r = out.report;
  if (o.checkpoint_every > 0 && r.epoch % o.checkpoint_every == 0) {
    save_checkpoint(o.checkpoint);
    out.checkpointed = true;
  }
  if (m.monitor && (r.epoch % o.validate_every == 0 || r.epoch == r.epochs)) {
    out.validated = true;
    out.validation = m.monitor->record(r.epoch);
    out.best_validation = m.monitor->best_score();
    out.best_epoch = m.monitor->best_epoch();
    if (o.patience > 0 && m.monitor->records_since_best() >= o.patience) {
      out.patience_ran_out = true;
      m.stopped = true;
    }
  }
  return out;
}

RunEpoch TrainingRun::run(const std::function<bool(const RunEpoch&)>& callback) {
  RunEpoch last;
  while (!finished()) {
    last = train_epoch();
    if (callback && !callback(last)) break;
  }
  return last;
}

void TrainingRun::save_checkpoint(const std::string& path) {
  Impl& m = *impl_;
  m.check_usable();
  if (!m.trainer)
    throw InvalidArgument("checkpoints are not supported for cdbn (train a crbm or fcrbm)");
  SafetensorsFile file = bundle_to_safetensors(m.bundle);
  file.metadata["crbm.kind"] = "checkpoint";
  put_training_state(file, m.trainer->state());
  write_safetensors(path, file);
}

ModelBundle& TrainingRun::bundle() {
  impl_->check_usable();
  return impl_->bundle;
}

const ValidationMonitor* TrainingRun::validation() const { return impl_->monitor.get(); }

ModelBundle TrainingRun::finish() {
  Impl& m = *impl_;
  m.check_usable();
  ModelBundle& b = m.bundle;
  b.info["epochs"] = std::to_string(m.trainer ? m.trainer->epoch() : m.last_epoch);
  // The parameters are the running mean when the last epoch has run (Trainer::train_epoch),
  // unless early stopping restores another epoch's below.
  bool averaged = m.averaged_steps > 0;
  if (m.monitor && !m.monitor->curve().empty()) {
    std::string curve;
    for (const auto& [epoch, score] : m.monitor->curve()) {
      char item[48];
      std::snprintf(item, sizeof item, "%s%d:%.5f", curve.empty() ? "" : ",", epoch, score);
      curve += item;
    }
    b.info["validation_curve"] = curve;
    b.info["validation_best_epoch"] = std::to_string(m.monitor->best_epoch());
    if (m.options.early_stop) {
      m.monitor->restore_best();
      b.info["epochs"] = std::to_string(m.monitor->best_epoch());
      if (m.monitor->best_epoch() != m.options.config.epochs) averaged = false;
    }
  }
  b.info.erase("rate_halved_at");
  b.info.erase("halved_rate_epochs");
  if (!m.rate_halved_at.empty()) {
    b.info["rate_halved_at"] = join_list(m.rate_halved_at, ",");
    // How long each halving held (absent: the rest of the run).
    if (m.options.config.halved_rate_epochs > 0)
      b.info["halved_rate_epochs"] = std::to_string(m.options.config.halved_rate_epochs);
  }
  b.info.erase("averaged_steps");
  b.info.erase("average_epochs");
  if (averaged) {
    b.info["averaged_steps"] = std::to_string(m.averaged_steps);
    b.info["average_epochs"] = std::to_string(m.options.config.average_epochs);
  }
  // At the precision the model file keeps them (float32), so that a model predicts the same before
  // and after it is saved (crbm predict's per-dimension errors show the difference).
  b.ar_coefficients.clear();
  for (double c : m.ar_fit->coefficients()) b.ar_coefficients.push_back(static_cast<float>(c));
  m.trainer.reset();
  m.dbn_trainer.reset();
  m.monitor.reset();
  m.spent = true;
  return std::move(b);
}

PredictionReport predict_data(ModelBundle& b, const TrainingData& data, PredictionOptions options,
                              const TrainingData* ar_data) {
  if (data.sequences.empty()) throw InvalidArgument("no data to predict: it holds no sequences");
  if (data.motion != b.has_pipeline) {
    throw InvalidArgument(b.has_pipeline
                              ? "the model was trained on BVH motion: give BVH files"
                              : "the model was trained on feature files: give .mat or .csv data");
  }
  if (data.sequences.front().dim != b.frame_dim()) {
    throw InvalidArgument("the data has " + std::to_string(data.sequences.front().dim) +
                          " dims, the model " + std::to_string(b.frame_dim()));
  }
  // The data's style names mapped onto the model's labels.
  const auto sequences =
      with_model_labels(data.sequences, data.sequence_styles(), b.styles, b.label_dim());
  if (options.ar_coefficients.empty()) options.ar_coefficients = b.ar_coefficients;
  if (ar_data) {
    options.ar_training = ar_data->sequences;
    options.training =
        with_model_labels(ar_data->sequences, ar_data->sequence_styles(), b.styles, b.label_dim());
  }
  PredictionReport report = evaluate_prediction(b, sequences, options);
  if (b.has_pipeline) {
    for (int k : b.pipeline.kept()) report.features.push_back(b.pipeline.raw_names()[k]);
  }
  return report;
}

}  // namespace crbm
