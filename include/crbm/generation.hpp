// The one sampler, for generation and prediction with any model: a CRBM, an FCRBM (labels per
// frame: one-hot, mixture weights or real values) or the layers of a conditional DBN.
//
// Per frame: start v at the previous frame plus init_noise * N(0,1); condition on the history (and
// labels) once; gibbs_steps alternating steps (sample h, set v to its mean); one final
// mean-field step with the hidden probabilities. In a DBN this runs in the top layer, and each
// lower layer then maps its hiddens down deterministically (E[v | h, past]). The histories then
// shift by one frame. Many independent streams advance together as one batch, and nothing in
// a step waits for the device or copies to the host.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "crbm/model.hpp"
#include "crbm/sequence_data.hpp"

namespace crbm {

struct CRBM_API SamplerConfig {
  int gibbs_steps = 30;      ///< per frame (CRBM demo 30, FCRBM release 100); 0: mean-field only
  float init_noise = 0.01f;  ///< stddev around the previous frame (CRBM demo 0.01, FCRBM 0.05)
  std::uint64_t seed = 1;
  /// The reference defaults for a model type: the FCRBM release's for fcrbm and factored-crbm,
  /// the CRBM demo's for the others.
  static SamplerConfig for_model(const std::string& type);
};

class CRBM_API Sampler {
 public:
  /// A sampler over `layers` (bottom first: one model, or a DBN's layers) for `streams`
  /// streams. Every layer needs order >= 1; labels go to the top layer.
  Sampler(std::vector<Model*> layers, std::int64_t streams, const SamplerConfig& config);
  Sampler(Model& model, std::int64_t streams, const SamplerConfig& config)
      : Sampler(std::vector<Model*>{&model}, streams, config) {}

  std::int64_t streams() const { return streams_; }
  Backend& backend() const { return layers_.front()->backend(); }
  /// Frames of history set_history() needs: the sum of the layers' orders.
  int history_frames() const { return history_frames_; }
  std::int64_t frame_dim() const { return layers_.front()->visible_dim(); }
  std::int64_t label_dim() const { return layers_.back()->label_dim(); }

  /// Sets every stream's history: `frames` is streams x (history_frames() * D), oldest frame
  /// first, on this backend. Upper layers' histories are inferred (their hidden probabilities).
  void set_history(const Tensor& frames);
  /// Host convenience for set_history (one upload).
  void set_history(const std::vector<float>& frames);
  /// Generates one frame per stream into `frame` (streams x D) given `labels` (streams x L;
  /// empty for models without labels), then advances the histories.
  void step(const Tensor& labels, const Tensor& frame);
  /// Generates `count` frames: out is count x (streams * D) (row t: frame t of every stream);
  /// label_schedule is count x (streams * L) (row t: the labels of frame t) or empty.
  void generate(std::int64_t count, const Tensor& label_schedule, const Tensor& out);
  /// The current history of the bottom layer (streams x order * D).
  const Tensor& history() const { return layers_state_.front().past[current_]; }

 private:
  struct LayerState {
    Tensor past[2];   // double-buffered history (streams x n * D_l)
    Tensor visible;   // this frame's visible of the layer (streams x D_l)
    Tensor last_row;  // i32: row of the latest frame of each stream in past viewed as frames
  };
  Tensor gather_index(const std::vector<std::int32_t>& rows);
  std::vector<Model*> layers_;
  std::int64_t streams_;
  SamplerConfig config_;
  int history_frames_ = 0;
  std::vector<LayerState> layers_state_;
  int current_ = 0;
  Tensor h_prob_, h_sample_;
  Rng rng_;
};

/// Seed histories for generation, one per style: `history_frames` frames from the middle of the
/// first sequence of each style that is long enough (sequence_styles[i] names sequence i's
/// style; empty: one seed under "" from the first long-enough sequence).
CRBM_API std::map<std::string, std::vector<float>> seed_histories(
    const std::vector<HostSequence>& sequences, const std::vector<std::string>& sequence_styles,
    int history_frames);

/// The index of style `name` in `styles`; InvalidArgument listing the valid names otherwise.
CRBM_API int style_index(const std::vector<std::string>& styles, const std::string& name);

/// Style labels frame by frame: none, one style, a blend of styles, transitions from style to
/// style with cross-fades, or raw label values (real-valued controls). Frame numbers count the
/// frames generated.
class CRBM_API LabelSchedule {
 public:
  /// A change of style at a frame (a transition key).
  struct Key {
    std::int64_t frame = 0;
    int style = 0;
  };
  /// No labels (for models without them).
  LabelSchedule() = default;
  /// Style `index` (one-hot) at every frame. InvalidArgument outside [0, labels).
  static LabelSchedule style(std::int64_t labels, int index);
  /// A mixture: weights by style index, normalised to sum 1 (a style may appear twice: the
  /// weights add). InvalidArgument for a negative weight or weights that are all 0.
  static LabelSchedule blend(std::int64_t labels,
                             const std::vector<std::pair<int, double>>& weights);
  /// Style keys[k].style from frame keys[k].frame (sorted here; the first applies before its
  /// frame too); over the `crossfade` frames before each key the weight moves linearly from the
  /// old style to the new one. InvalidArgument for no keys, a negative frame or crossfade.
  static LabelSchedule transition(std::int64_t labels, std::vector<Key> keys, int crossfade);
  /// These label values at every frame.
  static LabelSchedule values(std::vector<float> row);

  std::int64_t label_dim() const { return labels_; }
  /// The labels of frame `frame` (label_dim() values).
  std::vector<float> at(std::int64_t frame) const;
  /// Frames [first, first + count) as count x label_dim() values, row-major.
  std::vector<float> rows(std::int64_t first, std::int64_t count) const;
  /// The label with the most weight at `frame` (-1 without labels).
  int dominant(std::int64_t frame) const;

 private:
  enum class Kind { kNone, kFixed, kTransition };
  Kind kind_ = Kind::kNone;
  std::int64_t labels_ = 0;
  std::vector<float> fixed_;
  std::vector<Key> keys_;
  int crossfade_ = 0;
};

/// Generation from a trained model for the front ends (the command line, the C API, Python):
/// streams that start from a per-style seed history (or a given one), follow a label schedule,
/// and continue from call to call. One Sampler inside; the frames it returns are normalised
/// features (motion/motion_stream.hpp turns them into a clip with its root path).
class CRBM_API Generator {
 public:
  /// `layers` as the Sampler takes them; `styles` names the labels (may be empty; for a model
  /// without labels it names only seeds); `seeds`:
  /// history windows (history_frames x D normalised frames) by style name, "" for a model
  /// without styles. The schedule starts as the first style (none for unlabelled models), and
  /// every stream starts from that style's seed.
  Generator(std::vector<Model*> layers, std::vector<std::string> styles,
            std::map<std::string, std::vector<float>> seeds, std::int64_t streams,
            const SamplerConfig& config);

  std::int64_t streams() const { return sampler_.streams(); }
  std::int64_t frame_dim() const { return sampler_.frame_dim(); }
  std::int64_t label_dim() const { return sampler_.label_dim(); }
  int history_frames() const { return sampler_.history_frames(); }
  const std::vector<std::string>& styles() const { return styles_; }
  /// Frames generated so far (the schedule's frame numbers count from the first).
  std::int64_t frames() const { return frames_; }

  /// Follows `schedule` from now on (its frame numbers still count from the first frame).
  /// InvalidArgument when it has another label count than the model.
  void set_schedule(LabelSchedule schedule);
  const LabelSchedule& schedule() const { return schedule_; }
  /// The seed history for the style the schedule weights most at the next frame: that style's
  /// seed, else any seed, else the mean pose (zeros, in normalised units).
  std::vector<float> seed_history() const;
  /// Restarts every stream from `history` (history_frames x D, oldest first), e.g. the last
  /// frames of a clip to continue.
  void set_history(const std::vector<float>& history);
  /// Restarts every stream from seed_history().
  void reseed();

  /// Generates `count` more frames of every stream: count x D normalised values per stream.
  /// Error when a value is NaN or Inf (a diverged model).
  std::vector<std::vector<float>> generate(std::int64_t count);
  /// Generates one frame of every stream, staying on the device (streams x D: frame()).
  void step();
  /// The frame of every stream (streams x D) the last step() made, on the device; empty before
  /// the first step and after generate().
  const Tensor& frame() const { return frame_; }

 private:
  void upload_labels(std::int64_t first, std::int64_t count, Tensor& out);
  Sampler sampler_;
  std::vector<std::string> styles_;
  std::map<std::string, std::vector<float>> seeds_;
  LabelSchedule schedule_;
  std::int64_t frames_ = 0;
  Tensor frame_, step_labels_;
  std::vector<float> step_row_;  // the labels in step_labels_
};

/// One-step-ahead prediction (docs/evaluation.md): for every frame in `frames`
/// (indices into data, each with a full history), predicts the frame from its true history (and
/// labels) with the sampler's inner loop; writes predictions as rows of `out` (count x D).
CRBM_API void predict_frames(std::vector<Model*> layers, const SequenceData& data,
                             const std::vector<std::int32_t>& frames, const SamplerConfig& config,
                             const Tensor& out);

/// The autoregressive part of a one-step prediction alone: for every frame in `frames`, the
/// visible mean with every hidden unit off, E[v | h = 0, past, labels] = a^ (for the FCRBM
/// a + Av((Ap^T p) .* (Az^T z)), for the CRBM a + p A). A diagnostic beside the full prediction:
/// note that the visible biases a are learnt together with the hiddens' average contribution
/// E[h] W^T, which h = 0 also removes, so this is not by itself the best linear predictor the
/// directed weights hold. One model with Gaussian visibles and order >= 1; out is count x D.
CRBM_API void predict_autoregressive_part(Model& model, const SequenceData& data,
                                          const std::vector<std::int32_t>& frames,
                                          const Tensor& out);

/// As predict_autoregressive_part, with every frame's hiddens held at `hidden` (1 x H values,
/// e.g. mean_hidden_activation's) instead of 0: E[v | h = hidden, past, labels], the prediction
/// of a model whose hiddens carry no information about the frame, keeping their average
/// contribution to the visible mean.
CRBM_API void predict_with_fixed_hiddens(Model& model, const SequenceData& data,
                                         const std::vector<std::int32_t>& frames,
                                         const std::vector<float>& hidden, const Tensor& out);

/// The mean over `frames` of data (each with a full history) of the hidden probabilities
/// P(h = 1 | v, past, labels): 1 x H values.
CRBM_API std::vector<float> mean_hidden_activation(Model& model, const SequenceData& data,
                                                   const std::vector<std::int32_t>& frames);

}  // namespace crbm
