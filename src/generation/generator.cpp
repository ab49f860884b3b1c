// Label schedules and the Generator: what every front end's generation shares.
#include <algorithm>
#include <cmath>

#include "crbm/error.hpp"
#include "crbm/generation.hpp"
#include "crbm/text.hpp"

namespace crbm {

int style_index(const std::vector<std::string>& styles, const std::string& name) {
  for (std::size_t i = 0; i < styles.size(); ++i) {
    if (styles[i] == name) return static_cast<int>(i);
  }
  throw InvalidArgument("unknown style '" + name + "'; the model's styles are: " +
                        (styles.empty() ? "(none)" : join_list(styles)));
}

std::map<std::string, std::vector<float>> seed_histories(
    const std::vector<HostSequence>& sequences, const std::vector<std::string>& sequence_styles,
    int history_frames) {
  if (!sequence_styles.empty() && sequence_styles.size() != sequences.size()) {
    throw InvalidArgument("seed_histories: " + std::to_string(sequence_styles.size()) +
                          " style names for " + std::to_string(sequences.size()) + " sequences");
  }
  const std::int64_t n = history_frames;
  std::map<std::string, std::vector<float>> seeds;
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    const HostSequence& s = sequences[i];
    const std::string style = sequence_styles.empty() ? "" : sequence_styles[i];
    if (seeds.count(style) || s.rows < n) continue;
    const std::int64_t start = std::max<std::int64_t>(0, s.rows / 2 - n);
    seeds[style] = std::vector<float>(s.frames.begin() + start * s.dim,
                                      s.frames.begin() + (start + n) * s.dim);
    if (sequence_styles.empty()) break;
  }
  return seeds;
}

namespace {

void check_style(std::int64_t labels, int index) {
  if (index < 0 || index >= labels) {
    throw InvalidArgument("style index " + std::to_string(index) + " is outside [0, " +
                          std::to_string(labels) + ")");
  }
}

}  // namespace

LabelSchedule LabelSchedule::style(std::int64_t labels, int index) {
  check_style(labels, index);
  LabelSchedule s;
  s.kind_ = Kind::kFixed;
  s.labels_ = labels;
  s.fixed_.assign(static_cast<std::size_t>(labels), 0.0f);
  s.fixed_[static_cast<std::size_t>(index)] = 1.0f;
  return s;
}

LabelSchedule LabelSchedule::blend(std::int64_t labels,
                                   const std::vector<std::pair<int, double>>& weights) {
  LabelSchedule s;
  s.kind_ = Kind::kFixed;
  s.labels_ = labels;
  std::vector<double> row(static_cast<std::size_t>(labels), 0.0);
  double total = 0;
  for (const auto& [index, w] : weights) {
    check_style(labels, index);
    if (!(w >= 0) || !std::isfinite(w))
      throw InvalidArgument("blend weights must be finite and >= 0");
    row[static_cast<std::size_t>(index)] += w;
    total += w;
  }
  if (!(total > 0)) throw InvalidArgument("blend weights must not all be 0");
  for (double v : row) s.fixed_.push_back(static_cast<float>(v / total));
  return s;
}

LabelSchedule LabelSchedule::transition(std::int64_t labels, std::vector<Key> keys, int crossfade) {
  if (keys.empty()) throw InvalidArgument("a transition needs at least one key");
  if (crossfade < 0)
    throw InvalidArgument("the cross-fade must be >= 0 frames, got " + std::to_string(crossfade));
  for (const Key& k : keys) {
    check_style(labels, k.style);
    if (k.frame < 0)
      throw InvalidArgument("transition frames must be >= 0, got " + std::to_string(k.frame));
  }
  std::stable_sort(keys.begin(), keys.end(),
                   [](const Key& a, const Key& b) { return a.frame < b.frame; });
  LabelSchedule s;
  s.kind_ = Kind::kTransition;
  s.labels_ = labels;
  s.keys_ = std::move(keys);
  s.crossfade_ = crossfade;
  return s;
}

LabelSchedule LabelSchedule::values(std::vector<float> row) {
  for (float v : row) {
    if (!std::isfinite(v)) throw InvalidArgument("label values must be finite");
  }
  LabelSchedule s;
  s.kind_ = row.empty() ? Kind::kNone : Kind::kFixed;
  s.labels_ = static_cast<std::int64_t>(row.size());
  s.fixed_ = std::move(row);
  return s;
}

std::vector<float> LabelSchedule::at(std::int64_t frame) const {
  if (kind_ != Kind::kTransition) return fixed_;
  std::vector<float> row(static_cast<std::size_t>(labels_), 0.0f);
  std::size_t k = 0;
  while (k + 1 < keys_.size() && keys_[k + 1].frame <= frame) ++k;
  row[static_cast<std::size_t>(keys_[k].style)] = 1.0f;
  // Cross-fade over the frames before the next key.
  if (k + 1 < keys_.size() && crossfade_ > 0) {
    const std::int64_t start = keys_[k + 1].frame - crossfade_;
    if (frame >= start) {
      const float a = static_cast<float>(frame - start + 1) / static_cast<float>(crossfade_ + 1);
      row[static_cast<std::size_t>(keys_[k].style)] = 1 - a;
      row[static_cast<std::size_t>(keys_[k + 1].style)] += a;
    }
  }
  return row;
}

std::vector<float> LabelSchedule::rows(std::int64_t first, std::int64_t count) const {
  std::vector<float> out;
  out.reserve(static_cast<std::size_t>(count * labels_));
  for (std::int64_t f = first; f < first + count; ++f) {
    const auto row = at(f);
    out.insert(out.end(), row.begin(), row.end());
  }
  return out;
}

int LabelSchedule::dominant(std::int64_t frame) const {
  if (labels_ == 0) return -1;
  const auto row = at(frame);
  return static_cast<int>(std::max_element(row.begin(), row.end()) - row.begin());
}

Generator::Generator(std::vector<Model*> layers, std::vector<std::string> styles,
                     std::map<std::string, std::vector<float>> seeds, std::int64_t streams,
                     const SamplerConfig& config)
    : sampler_(std::move(layers), streams, config),
      styles_(std::move(styles)),
      seeds_(std::move(seeds)) {
  // A model without labels may still name styles: its seeds' (trained on labelled data).
  if (label_dim() > 0 && !styles_.empty() &&
      static_cast<std::int64_t>(styles_.size()) != label_dim()) {
    throw InvalidArgument("Generator: " + std::to_string(styles_.size()) + " style names for " +
                          std::to_string(label_dim()) + " labels");
  }
  const std::int64_t need = history_frames() * frame_dim();
  for (const auto& [style, history] : seeds_) {
    if (static_cast<std::int64_t>(history.size()) != need) {
      throw InvalidArgument("Generator: the seed history of '" + style + "' has " +
                            std::to_string(history.size()) + " values, need " +
                            std::to_string(need) + " (history frames x dim)");
    }
  }
  if (label_dim() > 0) schedule_ = LabelSchedule::style(label_dim(), 0);
  reseed();
}

void Generator::set_schedule(LabelSchedule schedule) {
  if (schedule.label_dim() != label_dim()) {
    throw InvalidArgument(
        label_dim() == 0 ? "this model takes no style labels"
                         : "the schedule has " + std::to_string(schedule.label_dim()) +
                               " label values, the model takes " + std::to_string(label_dim()));
  }
  schedule_ = std::move(schedule);
}

std::vector<float> Generator::seed_history() const {
  const int style = schedule_.dominant(frames_);
  const std::string name =
      style >= 0 && !styles_.empty() ? styles_[static_cast<std::size_t>(style)] : "";
  if (auto it = seeds_.find(name); it != seeds_.end()) return it->second;
  if (!seeds_.empty()) return seeds_.begin()->second;
  return std::vector<float>(static_cast<std::size_t>(history_frames() * frame_dim()),
                            0.0f);  // the mean pose
}

void Generator::set_history(const std::vector<float>& history) {
  const std::int64_t need = history_frames() * frame_dim();
  if (static_cast<std::int64_t>(history.size()) != need) {
    throw InvalidArgument("Generator::set_history: need " + std::to_string(need) +
                          " values (history frames x dim), got " + std::to_string(history.size()));
  }
  std::vector<float> all;
  all.reserve(static_cast<std::size_t>(need * streams()));
  for (std::int64_t s = 0; s < streams(); ++s)
    all.insert(all.end(), history.begin(), history.end());
  sampler_.set_history(all);
}

void Generator::reseed() { set_history(seed_history()); }

void Generator::upload_labels(std::int64_t first, std::int64_t count, Tensor& out) {
  const std::int64_t l = label_dim();
  if (l == 0) {
    out = Tensor();
    return;
  }
  Backend& be = sampler_.backend();
  const auto rows = schedule_.rows(first, count);  // count x L
  std::vector<float> all;                          // count x (streams * L)
  all.reserve(static_cast<std::size_t>(count * streams() * l));
  for (std::int64_t f = 0; f < count; ++f)
    for (std::int64_t s = 0; s < streams(); ++s)
      all.insert(all.end(), rows.begin() + f * l, rows.begin() + (f + 1) * l);
  if (out.rows() != count || out.cols() != streams() * l) out = be.alloc(count, streams() * l);
  be.upload(out, all.data(), all.size());
}

std::vector<std::vector<float>> Generator::generate(std::int64_t count) {
  if (count < 1)
    throw InvalidArgument("Generator::generate: frames must be >= 1, got " + std::to_string(count));
  Backend& be = sampler_.backend();
  const std::int64_t d = frame_dim(), n = streams();
  Tensor labels;
  upload_labels(frames_, count, labels);
  Tensor out = be.alloc(count, n * d);
  sampler_.generate(count, labels, out);
  frames_ += count;
  const auto host = be.download(out);
  for (float v : host) {
    if (!std::isfinite(v))
      throw Error("generation produced NaN or Inf (the model may be diverged)");
  }
  std::vector<std::vector<float>> streams_out(static_cast<std::size_t>(n));
  for (std::int64_t f = 0; f < count; ++f)
    for (std::int64_t s = 0; s < n; ++s)
      streams_out[static_cast<std::size_t>(s)].insert(
          streams_out[static_cast<std::size_t>(s)].end(), host.begin() + (f * n + s) * d,
          host.begin() + (f * n + s + 1) * d);
  frame_ = Tensor();  // step() sets it again
  return streams_out;
}

void Generator::step() {
  Backend& be = sampler_.backend();
  // The labels go up only when they change (a fixed style: once).
  if (label_dim() > 0) {
    std::vector<float> row = schedule_.at(frames_);
    if (step_labels_.empty() || row != step_row_) {
      upload_labels(frames_, 1, step_labels_);
      step_row_ = std::move(row);
    }
  }
  if (frame_.empty() || frame_.rows() != streams() || frame_.cols() != frame_dim())
    frame_ = be.alloc(streams(), frame_dim());
  // step_labels_ is 1 x (streams * L): one row per stream as the sampler takes them.
  sampler_.step(label_dim() > 0 ? step_labels_.reshaped(streams(), label_dim()) : Tensor(), frame_);
  ++frames_;
}

}  // namespace crbm
