#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/text.hpp"
#include "crbm/training.hpp"

namespace crbm {

const char* chain_start_name(ChainStart start) {
  return start == ChainStart::kPreviousFrame ? "previous-frame" : "data";
}

ChainStart parse_chain_start(const std::string& name) {
  if (name == "data") return ChainStart::kData;
  if (name == "previous-frame") return ChainStart::kPreviousFrame;
  throw InvalidArgument("unknown chain start '" + name + "'; valid choices: data, previous-frame");
}

TrainingConfig TrainingConfig::crbm_demo() {
  TrainingConfig c;
  c.epochs = 2000;
  c.cd_steps = 1;
  c.past_noise = 0.0f;
  return c;
}

TrainingConfig TrainingConfig::fcrbm_release() {
  TrainingConfig c;
  c.epochs = 200;
  c.cd_steps = 10;
  c.past_noise = 1.0f;
  return c;
}

TrainingConfig TrainingConfig::for_model(const std::string& type) {
  return type == "fcrbm" || type == "factored-crbm" ? fcrbm_release() : crbm_demo();
}

void TrainingConfig::validate() const {
  const auto bad = [](const std::string& what) { throw InvalidArgument("training: " + what); };
  if (epochs < 1) bad("epochs must be >= 1, got " + std::to_string(epochs));
  if (batch_size < 1) bad("batch size must be >= 1, got " + std::to_string(batch_size));
  if (cd_steps < 1) bad("CD steps must be >= 1, got " + std::to_string(cd_steps));
  if (momentum_delay < 0) bad("momentum delay must be >= 0");
  if (!std::isfinite(weight_decay) || weight_decay < 0) bad("weight decay must be finite, >= 0");
  if (!std::isfinite(momentum) || momentum < 0 || momentum >= 1) bad("momentum must be in [0, 1)");
  if (!std::isfinite(past_noise) || past_noise < 0) bad("past noise must be finite and >= 0");
  for (float v : past_noise_per_dim) {
    if (!std::isfinite(v) || v < 0) bad("every past noise per dimension must be finite and >= 0");
  }
  for (float v : past_offset_noise_per_dim) {
    if (!std::isfinite(v) || v < 0)
      bad("every past offset noise per dimension must be finite and >= 0");
  }
  if (!std::isfinite(learning_rate_scale) || learning_rate_scale < 0) {
    bad("learning rate scale must be finite and >= 0, got " + std::to_string(learning_rate_scale));
  }
  if (rate_decay_epochs < 0 || rate_decay_epochs > epochs) {
    bad("rate decay epochs must be in [0, epochs = " + std::to_string(epochs) + "], got " +
        std::to_string(rate_decay_epochs));
  }
  if (!std::isfinite(final_rate_fraction) || final_rate_fraction < 0 || final_rate_fraction > 1) {
    bad("final rate fraction must be in [0, 1], got " + std::to_string(final_rate_fraction));
  }
  if (halved_rate_epochs < 0) {
    bad("halved-rate epochs must be >= 0 (0: the rest of the run), got " +
        std::to_string(halved_rate_epochs));
  }
  if (divergence_retries < 0) {
    bad("divergence retries must be >= 0, got " + std::to_string(divergence_retries));
  }
  if (average_epochs < 0 || average_epochs > epochs) {
    bad("average epochs must be in [0, epochs = " + std::to_string(epochs) + "], got " +
        std::to_string(average_epochs));
  }
}

std::vector<float> past_offset_map(const std::vector<float>& stddev_per_dim, int order) {
  const auto d = static_cast<std::int64_t>(stddev_per_dim.size()), width = order * d;
  std::vector<float> map;
  if (order < 1) return map;
  for (std::int64_t j = 0; j < d; ++j) {
    const float s = stddev_per_dim[static_cast<std::size_t>(j)];
    if (!(s > 0)) continue;
    const std::size_t row = map.size();
    map.resize(row + static_cast<std::size_t>(width), 0.0f);
    for (std::int64_t k = 0; k < order; ++k) map[row + static_cast<std::size_t>(k * d + j)] = s;
  }
  return map;
}

float TrainingConfig::rate_factor(int epoch) const {
  const int start = epochs - rate_decay_epochs;  // the first epoch of the decay
  if (rate_decay_epochs == 0 || epoch < start) return 1.0f;
  const double progress = std::min(1.0, double(epoch - start + 1) / double(rate_decay_epochs));
  return static_cast<float>(1.0 - (1.0 - double(final_rate_fraction)) * progress);
}

int TrainingConfig::halvings_in(int epoch, const std::vector<int>& rate_halved_at) const {
  const int e = epoch + 1;  // the entries are 1-based epochs
  return static_cast<int>(std::count_if(rate_halved_at.begin(), rate_halved_at.end(), [&](int h) {
    return h <= e && (halved_rate_epochs == 0 || e < h + halved_rate_epochs);
  }));
}

std::string divergence_warning(const std::string& what, const EpochReport& r) {
  if (r.repeats == 0) return {};
  std::ostringstream text;
  text << what << " epoch " << r.epoch << " diverged (NaN or Inf): training went back to the start "
       << "of epoch " << r.repeated_from << " and on from there at half the learning rate";
  if (r.halved_until > 0) text << " until epoch " << r.halved_until;
  if (r.repeats > 1) text << " (" << r.repeats << " times)";
  text << "; the run goes on at " << r.rate_fraction << " of the rate set";
  return text.str();
}

CdWorkspace::CdWorkspace(Backend& be, const Model& model, std::int64_t r) : rows(r) {
  visible = be.alloc(r, model.visible_dim());
  if (model.order() > 0) past = be.alloc(r, model.order() * model.visible_dim());
  if (model.label_dim() > 0) labels = be.alloc(r, model.label_dim());
  negative = be.alloc(r, model.visible_dim());
  start = be.alloc(r, model.visible_dim());
  h_prob = be.alloc(r, model.hidden_dim());
  h_sample = be.alloc(r, model.hidden_dim());
  error = be.alloc(1, 1);
  error_sum = be.alloc(1, 1);
  be.fill(error_sum, 0.0f);
}

void contrastive_divergence(Model& model, const Batch& batch, int k, Rng& rng, CdWorkspace& ws,
                            const Tensor& chain_start) {
  Backend& be = model.backend();
  const std::int64_t b = batch.size();
  if (b < 1 || b > ws.rows || k < 1) {
    throw InvalidArgument("contrastive_divergence: batch of " + std::to_string(b) +
                          " rows for a workspace of " + std::to_string(ws.rows) +
                          ", k = " + std::to_string(k));
  }
  const float scale = 1.0f / static_cast<float>(b);
  const Tensor& v = batch.visible;
  const Tensor hp = ws.h_prob.rows(0, b), hs = ws.h_sample.rows(0, b);
  const Tensor vn = ws.negative.rows(0, b);
  // The passes below: the data's up, the chain start's when given, then k downs and k ups.
  Batch conditioned = batch;
  conditioned.passes = 2 * k + (chain_start.empty() ? 1 : 2);
  model.condition(conditioned);
  // Data statistics.
  model.up(v, hp, hs, rng.next(hs.size()));
  model.statistics(v, model.positive_phase_uses_samples() ? hs : hp, scale, false);
  // Model statistics after k steps from the sampled positive hiddens, or from hiddens sampled
  // given the chain's own start.
  if (!chain_start.empty()) {
    if (chain_start.rows() != b || chain_start.cols() != v.cols()) {
      throw InvalidArgument("contrastive_divergence: the chain start must be " + std::to_string(b) +
                            "x" + std::to_string(v.cols()) + ", got " + chain_start.describe());
    }
    model.up(chain_start, hp, hs, rng.next(hs.size()));
  }
  for (int step = 1; step <= k; ++step) {
    model.down(hs, vn);
    if (step == 1) {
      be.squared_distance(v, vn, ws.error);
      be.axpby(1.0f, ws.error, 1.0f, ws.error_sum);
    }
    if (step < k) {
      model.up(vn, hp, hs, rng.next(hs.size()));
    } else {
      model.up(vn, hp, Tensor(), RandomDraw{});
    }
  }
  model.statistics(vn, hp, -scale, true);
}

Trainer::Trainer(Model& model, const SequenceData& data, const TrainingConfig& config,
                 std::vector<std::int32_t> frames)
    : model_(model),
      data_(data),
      config_(config),
      frames_(std::move(frames)),
      ws_(model.backend(), model, config.batch_size) {
  config_.validate();
  if (data.dim() != model.visible_dim()) {
    throw InvalidArgument("training: the data has " + std::to_string(data.dim()) +
                          " dims per frame, the " + model.type() + " has " +
                          std::to_string(model.visible_dim()) + " visible units");
  }
  if (data.label_dim() != model.label_dim()) {
    throw InvalidArgument("training: the data has " + std::to_string(data.label_dim()) +
                          " labels per frame, the " + model.type() + " expects " +
                          std::to_string(model.label_dim()));
  }
  if (data.frames.backend() != &model.backend()) {
    throw InvalidArgument("training: the data lives on another backend than the model");
  }
  if (config_.chain_start == ChainStart::kPreviousFrame && model.order() < 1) {
    throw InvalidArgument(
        "training: a chain that starts at the previous frame needs a model with history");
  }
  if (frames_.empty()) frames_ = data.valid_frames(model.order());
  if (frames_.empty()) {
    throw InvalidArgument("training: no frame has " + std::to_string(model.order()) +
                          " frames of history inside its sequence");
  }
  for (auto f : frames_) {
    if (f < model.order() || f >= data.total_frames()) {
      throw InvalidArgument("training: frame " + std::to_string(f) + " has no full history");
    }
  }
  if (model.groups_rows_by_label() && data.label_dim() > 0) {
    // One download, at the start: equal label rows (bit for bit) get one id.
    const auto labels = model.backend().download(data.labels);
    const std::size_t l = static_cast<std::size_t>(data.label_dim());
    std::map<std::vector<float>, std::int32_t> ids;
    label_key_.resize(static_cast<std::size_t>(data.total_frames()));
    for (std::size_t t = 0; t < label_key_.size(); ++t) {
      std::vector<float> row(labels.begin() + static_cast<std::ptrdiff_t>(t * l),
                             labels.begin() + static_cast<std::ptrdiff_t>((t + 1) * l));
      label_key_[t] =
          ids.emplace(std::move(row), static_cast<std::int32_t>(ids.size())).first->second;
    }
  }
  if (!config_.past_noise_per_dim.empty()) {
    const std::int64_t d = model.visible_dim(), width = model.order() * d;
    if (static_cast<std::int64_t>(config_.past_noise_per_dim.size()) != d) {
      throw InvalidArgument("training: " + std::to_string(config_.past_noise_per_dim.size()) +
                            " past noise values per dimension for the " + model.type() + "'s " +
                            std::to_string(d) + " visible units");
    }
    if (width > 0) {
      std::vector<float> std_rows(static_cast<std::size_t>(config.batch_size * width));
      for (std::size_t i = 0; i < std_rows.size(); ++i)
        std_rows[i] = config_.past_noise_per_dim[i % static_cast<std::size_t>(width) %
                                                 static_cast<std::size_t>(d)];
      past_noise_std_ = model.backend().alloc(config.batch_size, width);
      model.backend().upload(past_noise_std_, std_rows.data(), std_rows.size());
      past_noise_draw_ = model.backend().alloc(config.batch_size, width);
    }
  }
  if (!config_.past_offset_noise_per_dim.empty()) {
    const std::int64_t d = model.visible_dim(), width = model.order() * d;
    if (static_cast<std::int64_t>(config_.past_offset_noise_per_dim.size()) != d) {
      throw InvalidArgument(
          "training: " + std::to_string(config_.past_offset_noise_per_dim.size()) +
          " past offset noise values per dimension for the " + model.type() + "'s " +
          std::to_string(d) + " visible units");
    }
    const std::vector<float> map =
        past_offset_map(config_.past_offset_noise_per_dim, model.order());
    if (!map.empty()) {
      const auto m = static_cast<std::int64_t>(map.size()) / width;
      past_offset_map_ = model.backend().alloc(m, width);
      model.backend().upload(past_offset_map_, map.data(), map.size());
      past_offset_draw_ = model.backend().alloc(config.batch_size, m);
    }
  }
  order_ = model.backend().alloc(static_cast<std::int64_t>(frames_.size()), 1, DType::kI32);
  health_ = model.backend().alloc(3, 1);
  if (config_.divergence_retries > 0) {
    for (EpochStart& start : starts_) {
      for (const auto& p : model.parameters()) {
        start.values.push_back(model.backend().alloc(p.value.rows(), p.value.cols()));
        start.increments.push_back(model.backend().alloc(p.value.rows(), p.value.cols()));
      }
    }
  }
  model.reserve(config.batch_size);
}

void Trainer::step(std::int64_t first, std::int64_t count, Rng& rng, float momentum,
                   float rate_factor, bool extra) {
  Backend& be = model_.backend();
  const Tensor index = (extra ? extra_index_ : order_).rows(first, count);
  Batch batch;
  batch.visible = ws_.visible.rows(0, count);
  be.gather_rows(data_.frames, index, batch.visible);
  if (model_.order() > 0) {
    batch.past = ws_.past.rows(0, count);
    be.gather_history(data_.frames, index, model_.order(), batch.past);
    if (!past_noise_std_.empty()) {  // N(0, 1) scaled by each value's stddev
      const Tensor draw = past_noise_draw_.rows(0, count);
      be.gaussian(draw, 0.0f, 1.0f, rng.next(batch.past.size()));
      be.hadamard(draw, past_noise_std_.rows(0, count), draw);
      be.axpby(1.0f, draw, 1.0f, batch.past);
    } else if (config_.past_noise > 0) {
      be.add_gaussian(batch.past, config_.past_noise, rng.next(batch.past.size()));
    }
    if (!past_offset_map_.empty()) {  // one offset per row and noisy dimension, every frame
      const Tensor draw = past_offset_draw_.rows(0, count);
      be.gaussian(draw, 0.0f, 1.0f, rng.next(draw.size()));
      be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, draw, past_offset_map_, 1.0f, batch.past);
    }
    if (extra && !extra_map_.empty()) {  // each extra row's own shift, in every past frame
      be.gemm(Transpose::kNo, Transpose::kNo, 1.0f, extra_offset_rows_.rows(first, count),
              extra_map_, 1.0f, batch.past);
    }
  }
  if (model_.label_dim() > 0) {
    batch.labels = ws_.labels.rows(0, count);
    be.gather_rows(data_.labels, index, batch.labels);
  }
  Tensor start;
  if (config_.chain_start == ChainStart::kPreviousFrame) {
    start = ws_.start.rows(0, count);
    be.gather_history(data_.frames, index, 1, start);  // each row's previous frame
  }
  const auto& groups = extra ? extra_groups_ : batch_groups_;
  if (!groups.empty())
    batch.label_groups = groups[static_cast<std::size_t>(first / config_.batch_size)];
  contrastive_divergence(model_, batch, config_.cd_steps, rng, ws_, start);
  for (auto& p : model_.parameters()) {
    be.momentum_update(p.value, p.gradient, p.increment,
                       p.learning_rate * config_.learning_rate_scale * rate_factor, momentum,
                       p.decay ? config_.weight_decay : 0.0f);
  }
  if (config_.average_epochs > 0 && epoch_ >= config_.average_start()) accumulate_average();
}

std::vector<std::vector<std::int64_t>> Trainer::order_by_label(
    std::vector<std::int32_t>& frames, std::vector<std::size_t>* moved) const {
  std::vector<std::vector<std::int64_t>> groups;
  if (label_key_.empty() || frames.empty()) return groups;
  const auto key = [&](std::size_t i) { return label_key_[static_cast<std::size_t>(frames[i])]; };
  const std::size_t count = frames.size(), batch = static_cast<std::size_t>(config_.batch_size);
  std::vector<std::size_t> perm(count);
  for (std::size_t i = 0; i < count; ++i) perm[i] = i;
  for (std::size_t first = 0; first < count; first += batch) {
    const auto begin = perm.begin() + static_cast<std::ptrdiff_t>(first);
    const auto end = perm.begin() + static_cast<std::ptrdiff_t>(std::min(count, first + batch));
    std::stable_sort(begin, end, [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
    std::vector<std::int64_t> starts;
    for (auto it = begin; it != end; ++it) {
      if (it == begin || key(*it) != key(*(it - 1))) starts.push_back(it - begin);
    }
    groups.push_back(std::move(starts));
  }
  std::vector<std::int32_t> sorted(count);
  for (std::size_t i = 0; i < count; ++i) sorted[i] = frames[perm[i]];
  frames = std::move(sorted);
  if (moved) *moved = std::move(perm);
  return groups;
}

void Trainer::set_extra_rows(std::vector<std::int32_t> frames, std::vector<int> dims,
                             std::vector<float> offsets) {
  check_extra_rows(frames, dims, offsets);
  apply_extra_rows(std::move(frames), std::move(dims), std::move(offsets));
}

void Trainer::check_extra_rows(const std::vector<std::int32_t>& frames,
                               const std::vector<int>& dims,
                               const std::vector<float>& offsets) const {
  const std::int64_t d = data_.dim();
  for (std::size_t j = 0; j < dims.size(); ++j) {
    if (dims[j] < 0 || dims[j] >= d || (j > 0 && dims[j] <= dims[j - 1])) {
      throw InvalidArgument("extra rows: dimension " + std::to_string(dims[j]) +
                            " is out of range or order (the dimensions ascend, from 0 to " +
                            std::to_string(d - 1) + ")");
    }
  }
  if (offsets.size() != frames.size() * dims.size()) {
    throw InvalidArgument("extra rows: " + std::to_string(offsets.size()) + " offsets for " +
                          std::to_string(frames.size()) + " frames and " +
                          std::to_string(dims.size()) +
                          " dimensions (one per frame and dimension)");
  }
  for (float v : offsets) {
    if (!std::isfinite(v)) throw InvalidArgument("extra rows: an offset is not finite");
  }
  if (!dims.empty() && !frames.empty() && model_.order() < 1)
    throw InvalidArgument("extra rows: shifted pasts need a model with history (order >= 1)");
  std::vector<char> valid(static_cast<std::size_t>(data_.total_frames()), 0);
  for (auto f : data_.valid_frames(model_.order())) valid[static_cast<std::size_t>(f)] = 1;
  for (auto f : frames) {
    if (f < 0 || f >= data_.total_frames() || !valid[static_cast<std::size_t>(f)]) {
      throw InvalidArgument("extra rows: frame " + std::to_string(f) + " has no " +
                            std::to_string(model_.order()) + "-frame history inside its sequence");
    }
  }
}

void Trainer::apply_extra_rows(std::vector<std::int32_t> frames, std::vector<int> dims,
                               std::vector<float> offsets) {
  Backend& be = model_.backend();
  const std::size_t m = dims.size(), count = frames.size();
  std::vector<std::size_t> moved;  // each row's index before
  extra_groups_ = order_by_label(frames, &moved);
  if (!moved.empty()) {
    std::vector<float> o(offsets.size());
    for (std::size_t i = 0; i < count; ++i) {
      std::copy_n(offsets.begin() + static_cast<std::ptrdiff_t>(moved[i] * m), m,
                  o.begin() + static_cast<std::ptrdiff_t>(i * m));
    }
    offsets = std::move(o);
  }
  extra_index_ = Tensor();
  extra_offset_rows_ = Tensor();
  extra_map_ = Tensor();
  if (count > 0) {
    extra_index_ = be.alloc(static_cast<std::int64_t>(count), 1, DType::kI32);
    be.upload(extra_index_, frames.data(), frames.size());
    if (m > 0) {
      extra_offset_rows_ = be.alloc(static_cast<std::int64_t>(count), static_cast<std::int64_t>(m));
      be.upload(extra_offset_rows_, offsets.data(), offsets.size());
      std::vector<float> ones(static_cast<std::size_t>(data_.dim()), 0.0f);
      for (int j : dims) ones[static_cast<std::size_t>(j)] = 1.0f;
      const std::vector<float> map = past_offset_map(ones, model_.order());
      extra_map_ = be.alloc(static_cast<std::int64_t>(m), model_.order() * data_.dim());
      be.upload(extra_map_, map.data(), map.size());
    }
  }
  extra_frames_ = std::move(frames);
  extra_dims_ = std::move(dims);
  extra_offsets_ = std::move(offsets);
}

void Trainer::accumulate_average() {
  // The running mean after n steps: m_n = m_{n-1} + (p - m_{n-1}) / n, on the device.
  Backend& be = model_.backend();
  auto& params = model_.parameters();
  if (average_.empty()) {
    for (const auto& p : params) average_.push_back(be.alloc(p.value.rows(), p.value.cols()));
  }
  ++averaged_steps_;
  for (std::size_t i = 0; i < params.size(); ++i) {
    if (averaged_steps_ == 1) {
      be.copy(params[i].value, average_[i]);
    } else {
      const float w = 1.0f / static_cast<float>(averaged_steps_);
      be.axpby(w, params[i].value, 1.0f - w, average_[i]);
    }
  }
}

bool Trainer::keeps_starts() const {
  return config_.divergence_retries > static_cast<int>(rate_halved_at_.size());
}

void Trainer::allocate_average(std::vector<Tensor>& list) const {
  for (std::size_t i = list.size(); i < model_.parameters().size(); ++i) {
    const Tensor& v = model_.parameters()[i].value;
    list.push_back(model_.backend().alloc(v.rows(), v.cols()));
  }
}

void Trainer::keep_epoch_start() {
  Backend& be = model_.backend();
  EpochStart& start = starts_[epoch_ % 2];
  const auto& params = model_.parameters();
  for (std::size_t i = 0; i < params.size(); ++i) {
    be.copy(params[i].value, start.values[i]);
    be.copy(params[i].increment, start.increments[i]);
  }
  start.averaged_steps = averaged_steps_;
  if (averaged_steps_ > 0) {
    allocate_average(start.average);
    for (std::size_t i = 0; i < average_.size(); ++i) be.copy(average_[i], start.average[i]);
  }
  start.epoch = epoch_;
}

void Trainer::go_back_to(const EpochStart& start) {
  Backend& be = model_.backend();
  auto& params = model_.parameters();
  for (std::size_t i = 0; i < params.size(); ++i) {
    be.copy(start.values[i], params[i].value);
    be.copy(start.increments[i], params[i].increment);
  }
  averaged_steps_ = start.averaged_steps;
  if (averaged_steps_ == 0) {
    average_.clear();  // averaging starts afresh when the run gets to it again
  } else {
    allocate_average(average_);
    for (std::size_t i = 0; i < average_.size(); ++i) be.copy(start.average[i], average_[i]);
  }
  epoch_ = start.epoch;
}

EpochReport Trainer::train_epoch() {
  const int target = epoch_;  // the 0-based epoch this call finishes
  int repeats = 0;
  for (;;) {
    if (keeps_starts()) keep_epoch_start();
    EpochReport report = run_epoch();
    if (std::isfinite(report.reconstruction_error) && std::isfinite(report.parameter_norm)) {
      if (++epoch_ <= target) continue;  // an epoch before the target, trained again
      report.repeats = repeats;
      if (repeats > 0) report.repeated_from = rate_halved_at_.back();
      report.rate_halvings = static_cast<int>(rate_halved_at_.size());
      report.rate_fraction = std::ldexp(1.0, -config_.halvings_in(target, rate_halved_at_));
      if (repeats > 0 && config_.halved_rate_epochs > 0) {
        const int until = rate_halved_at_.back() + config_.halved_rate_epochs - 1;
        if (until < config_.epochs) report.halved_until = until;  // else to the run's end
      }
      return report;
    }
    const int halvings = static_cast<int>(rate_halved_at_.size());
    if (!keeps_starts()) {
      std::string after;
      if (halvings > 0) {
        std::ostringstream text;
        text << " at " << std::ldexp(1.0, -config_.halvings_in(epoch_, rate_halved_at_))
             << " of the learning rate set, which had been halved " << halvings
             << (halvings == 1 ? " time" : " times") << " after divergences (from epochs";
        for (std::size_t i = 0; i < rate_halved_at_.size(); ++i)
          text << (i ? ", " : " ") << rate_halved_at_[i];
        text << "), the limit of " << config_.divergence_retries << " divergence retries";
        after = text.str();
      }
      throw TrainingDiverged("training diverged in epoch " + std::to_string(report.epoch) + after +
                             ": the reconstruction error is " +
                             std::to_string(report.reconstruction_error) +
                             " and the parameter norm " + std::to_string(report.parameter_norm) +
                             " (lower the learning rate)");
    }
    // Back to the start of the epoch before (kept unless this is the first epoch, or the first
    // after a resume from a state without it), at half the rate from there on (for
    // halved_rate_epochs epochs when set). The kept increments halve with it when that epoch
    // runs (run_epoch rescales them as the rate changes).
    EpochStart& before = starts_[(epoch_ + 1) % 2];
    EpochStart& back = epoch_ > 0 && before.epoch == epoch_ - 1 ? before : starts_[epoch_ % 2];
    go_back_to(back);
    rate_halved_at_.push_back(epoch_ + 1);
    ++repeats;
  }
}

EpochReport Trainer::run_epoch() {
  const auto start = std::chrono::steady_clock::now();
  Backend& be = model_.backend();
  const int e = epoch_;
  // Minibatch order and random draws depend only on (seed, epoch): a resumed run repeats them.
  std::vector<std::int32_t> order = frames_;
  std::uint64_t state = config_.seed * 0x100000001B3ULL + static_cast<std::uint64_t>(e);
  for (std::size_t i = order.size(); i > 1; --i) {
    const std::size_t j = static_cast<std::size_t>(splitmix64(state) % i);
    std::swap(order[i - 1], order[j]);
  }
  batch_groups_ = order_by_label(order);
  be.upload(order_, order.data(), order.size());
  Rng rng(config_.seed, /*stream=*/1 + static_cast<std::uint64_t>(e));
  const float momentum = e < config_.momentum_delay ? 0.0f : config_.momentum;
  // Each halving after a divergence is a power of two: exact, as a run at that rate scale. The
  // increments (momentum) are in units of the rate they were made with, the epoch before's:
  // when a halving starts or runs out, they change with the rate, as restore() rescales them.
  const int halvings = config_.halvings_in(e, rate_halved_at_);
  const int halvings_before = e > 0 ? config_.halvings_in(e - 1, rate_halved_at_) : 0;
  if (halvings != halvings_before) {
    const float ratio = std::ldexp(1.0f, halvings_before - halvings);
    for (auto& p : model_.parameters()) be.scale(p.increment, ratio);
  }
  const float rate_factor = std::ldexp(config_.rate_factor(e), -halvings);
  be.fill(ws_.error_sum, 0.0f);
  const std::int64_t n = static_cast<std::int64_t>(order.size());
  std::int64_t batches = 0;
  for (std::int64_t first = 0; first < n; first += config_.batch_size) {
    step(first, std::min(config_.batch_size, n - first), rng, momentum, rate_factor);
    ++batches;
  }
  // The error sum of the regular rows: the extra ones are not the data's frames as they are.
  be.copy(ws_.error_sum, health_.row(0));
  const auto extra = static_cast<std::int64_t>(extra_frames_.size());
  for (std::int64_t first = 0; first < extra; first += config_.batch_size) {
    step(first, std::min(config_.batch_size, extra - first), rng, momentum, rate_factor, true);
    ++batches;
  }
  // After the last epoch, the averaged parameters become the model's.
  const bool use_average = epoch_ + 1 == config_.epochs && averaged_steps_ > 0;
  if (use_average) {
    auto& params = model_.parameters();
    for (std::size_t i = 0; i < params.size(); ++i) be.copy(average_[i], params[i].value);
  }
  // The error sum and the parameters' sum of squares come back in one download, the one wait of
  // the epoch; a NaN or Inf anywhere in the parameters shows in the second.
  be.fill(health_.row(1), 0.0f);
  for (const auto& p : model_.parameters()) {
    be.sum_squares(p.value, health_.row(2));
    be.axpby(1.0f, health_.row(2), 1.0f, health_.row(1));
  }
  float health[2] = {0, 0};
  be.download(health_.rows(0, 2), health, 2);
  EpochReport report;
  report.epoch = epoch_ + 1;
  report.epochs = config_.epochs;
  report.reconstruction_error = health[0] / static_cast<double>(n);
  report.parameter_norm = std::sqrt(static_cast<double>(health[1]));
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report.batches = batches;
  report.frames = n;
  report.extra_rows = extra;
  if (use_average) report.averaged_steps = averaged_steps_;
  return report;
}

EpochReport Trainer::run(const EpochCallback& callback) {
  const auto start = std::chrono::steady_clock::now();
  EpochReport report;
  while (epoch_ < config_.epochs) {
    report = train_epoch();
    report.elapsed_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (callback && !callback(report)) break;
  }
  return report;
}

TrainingState Trainer::state() const {
  TrainingState state;
  state.epoch = epoch_;
  state.seed = config_.seed;
  state.learning_rate_scale = config_.learning_rate_scale;
  for (const auto& p : model_.parameters()) {
    state.increments.push_back(
        {p.name, p.increment.rows(), p.increment.cols(), model_.backend().download(p.increment)});
  }
  state.averaged_steps = averaged_steps_;
  state.average_start = config_.average_start();
  state.rate_halved_at = rate_halved_at_;
  state.halved_rate_epochs = config_.halved_rate_epochs;
  const EpochStart& previous = starts_[(epoch_ + 1) % 2];
  if (epoch_ > 0 && previous.epoch == epoch_ - 1) {
    const auto& params = model_.parameters();
    for (std::size_t i = 0; i < params.size(); ++i) {
      const Tensor& v = previous.values[i];
      state.previous_values.push_back(
          {params[i].name, v.rows(), v.cols(), model_.backend().download(v)});
      state.previous_increments.push_back(
          {params[i].name, v.rows(), v.cols(), model_.backend().download(previous.increments[i])});
      if (previous.averaged_steps > 0) {
        state.previous_averages.push_back(
            {params[i].name, v.rows(), v.cols(), model_.backend().download(previous.average[i])});
      }
    }
    state.previous_averaged_steps = previous.averaged_steps;
  }
  state.extra_frames = extra_frames_;
  state.extra_dims = extra_dims_;
  state.extra_offsets = extra_offsets_;
  const auto& params = model_.parameters();
  for (std::size_t i = 0; i < average_.size(); ++i) {
    state.averages.push_back({params[i].name, average_[i].rows(), average_[i].cols(),
                              model_.backend().download(average_[i])});
  }
  return state;
}

void Trainer::restore(const TrainingState& state) {
  if (state.epoch < 0)
    throw InvalidArgument("the training state's epoch is negative (" + std::to_string(state.epoch) +
                          ")");
  if (!(state.learning_rate_scale > 0) || !std::isfinite(state.learning_rate_scale)) {
    throw InvalidArgument("the training state's learning-rate scale must be positive, got " +
                          std::to_string(state.learning_rate_scale));
  }
  if (state.halved_rate_epochs < 0) {
    throw InvalidArgument("the training state's halved-rate epochs must be >= 0, got " +
                          std::to_string(state.halved_rate_epochs));
  }
  if (!state.rate_halved_at.empty() && state.halved_rate_epochs != config_.halved_rate_epochs) {
    // Its halvings would hold for another number of epochs: the rate of epochs already run,
    // and the units of the momentum carried over, would no longer be the run's.
    const auto span = [](int w) {
      return w == 0 ? std::string("for the rest of the run (0)")
                    : "for " + std::to_string(w) + " epochs";
    };
    throw InvalidArgument(
        std::string("the training state halved the learning rate after a divergence, from epoch") +
        (state.rate_halved_at.size() > 1 ? "s " : " ") +
        join_list(state.rate_halved_at, ", ", [](int e) { return std::to_string(e); }) + ", " +
        span(state.halved_rate_epochs) + "; resume with halved-rate epochs " +
        std::to_string(state.halved_rate_epochs) + " (this run has " +
        std::to_string(config_.halved_rate_epochs) + ")");
  }
  auto& params = model_.parameters();
  // Per parameter, its entry in `list` (InvalidArgument when one is missing or misshapen).
  const auto match = [&](const std::vector<TrainingState::Increment>& list, const char* what) {
    std::vector<const TrainingState::Increment*> found;
    for (const auto& p : params) {
      const auto it =
          std::find_if(list.begin(), list.end(),
                       [&](const TrainingState::Increment& i) { return i.name == p.name; });
      if (it == list.end()) {
        throw InvalidArgument(std::string("the training state has no ") + what +
                              " for parameter '" + p.name + "'");
      }
      if (it->rows != p.value.rows() || it->cols != p.value.cols() ||
          static_cast<std::int64_t>(it->values.size()) != it->rows * it->cols) {
        throw InvalidArgument(std::string("the training state's ") + what + " for '" + p.name +
                              "' is " + std::to_string(it->rows) + "x" + std::to_string(it->cols) +
                              ", the model needs " + std::to_string(p.value.rows()) + "x" +
                              std::to_string(p.value.cols()));
      }
      found.push_back(&*it);
    }
    return found;
  };
  const auto increments = match(state.increments, "increment");
  // Inside this run's averaging window the state must carry the mean from the window's start;
  // before it, whatever mean it carries belongs to another run and is not used.
  const bool averaging = config_.average_epochs > 0 && state.epoch > config_.average_start();
  std::vector<const TrainingState::Increment*> averages;
  if (averaging) {
    if (state.averaged_steps < 1 || state.average_start != config_.average_start()) {
      throw InvalidArgument(
          "the training state is at epoch " + std::to_string(state.epoch) +
          ", inside the averaging of the last " + std::to_string(config_.average_epochs) +
          " epochs (from epoch " + std::to_string(config_.average_start() + 1) +
          "), but holds no running mean from that epoch: resume from a checkpoint at or before "
          "epoch " +
          std::to_string(config_.average_start()) + ", or average as that run did");
    }
    averages = match(state.averages, "running mean");
  }
  // The start of the epoch before, for a divergence in the next epoch (when the state has it
  // and this trainer keeps starts). Checked with the rest before anything is uploaded, so that a
  // malformed state leaves the trainer as it was.
  const bool previous = !state.previous_values.empty() && keeps_starts();
  std::vector<const TrainingState::Increment*> previous_values, previous_incs, previous_means;
  if (previous) {
    if (state.epoch < 1)
      throw InvalidArgument("the training state has a previous epoch's start at epoch 0");
    previous_values = match(state.previous_values, "previous epoch's value");
    previous_incs = match(state.previous_increments, "previous epoch's increment");
    if (state.previous_averaged_steps > 0)
      previous_means = match(state.previous_averages, "previous epoch's running mean");
  }
  check_extra_rows(state.extra_frames, state.extra_dims, state.extra_offsets);
  for (std::size_t i = 0; i < params.size(); ++i) {
    model_.backend().upload(params[i].increment, increments[i]->values.data(),
                            increments[i]->values.size());
  }
  apply_extra_rows(state.extra_frames, state.extra_dims, state.extra_offsets);
  average_.clear();
  averaged_steps_ = 0;
  if (averaging) {
    for (std::size_t i = 0; i < params.size(); ++i) {
      average_.push_back(model_.backend().alloc(params[i].value.rows(), params[i].value.cols()));
      model_.backend().upload(average_[i], averages[i]->values.data(), averages[i]->values.size());
    }
    averaged_steps_ = state.averaged_steps;
  }
  epoch_ = state.epoch;
  rate_halved_at_ = state.rate_halved_at;
  for (EpochStart& start : starts_) start.epoch = -1;
  if (previous) {
    EpochStart& start = starts_[(state.epoch - 1) % 2];
    for (std::size_t i = 0; i < params.size(); ++i) {
      model_.backend().upload(start.values[i], previous_values[i]->values.data(),
                              previous_values[i]->values.size());
      model_.backend().upload(start.increments[i], previous_incs[i]->values.data(),
                              previous_incs[i]->values.size());
    }
    start.averaged_steps = state.previous_averaged_steps;
    if (start.averaged_steps > 0) {
      allocate_average(start.average);
      for (std::size_t i = 0; i < params.size(); ++i) {
        model_.backend().upload(start.average[i], previous_means[i]->values.data(),
                                previous_means[i]->values.size());
      }
    }
    start.epoch = state.epoch - 1;
  }
  // The increments (momentum) are in units of the rate they were made with: resuming at another
  // rate (e.g. lower, after a divergence) rescales them, or the old velocity would carry on.
  if (state.learning_rate_scale != config_.learning_rate_scale) {
    const float ratio = config_.learning_rate_scale / state.learning_rate_scale;
    for (auto& p : params) model_.backend().scale(p.increment, ratio);
    for (EpochStart& start : starts_) {
      if (start.epoch >= 0)
        for (const Tensor& inc : start.increments) model_.backend().scale(inc, ratio);
    }
  }
}

DbnTrainer::DbnTrainer(ConditionalDbn& dbn, const SequenceData& data, const TrainingConfig& config)
    : dbn_(dbn), data_(data), config_(config) {
  if (dbn.layer_count() > 0) trainer_ = std::make_unique<Trainer>(dbn.layer(0), data, config);
}

DbnTrainer::~DbnTrainer() = default;

EpochReport DbnTrainer::train_epoch() {
  if (!trainer_)
    throw InvalidArgument("the DBN's training is finished: every layer has had its epochs");
  const EpochReport report = trainer_->train_epoch();
  if (trainer_->epoch() >= config_.epochs) {
    if (layer_ + 1 < dbn_.layer_count()) {
      SequenceData next = dbn_.filter(layer_, layer_ == 0 ? data_ : filtered_);
      trainer_.reset();
      filtered_ = std::move(next);
      ++layer_;
      // The per-dimension noise is for the data's dimensions: the layers above, whose
      // visibles are the hiddens below, take the one stddev.
      TrainingConfig upper = config_;
      upper.past_noise_per_dim.clear();
      upper.past_offset_noise_per_dim.clear();
      trainer_ = std::make_unique<Trainer>(dbn_.layer(layer_), filtered_, upper);
    } else {
      trainer_.reset();
    }
  }
  return report;
}

void train_dbn(ConditionalDbn& dbn, const SequenceData& data, const TrainingConfig& config,
               const std::function<bool(std::size_t, const EpochReport&)>& callback) {
  const auto start = std::chrono::steady_clock::now();
  DbnTrainer trainer(dbn, data, config);
  while (!trainer.finished()) {
    const std::size_t layer = trainer.layer();
    EpochReport r = trainer.train_epoch();
    r.elapsed_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (callback && !callback(layer, r)) break;
  }
}

}  // namespace crbm
