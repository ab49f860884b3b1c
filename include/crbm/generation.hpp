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
#include <memory>
#include <string>
#include <vector>

#include "crbm/model.hpp"
#include "crbm/sequence_data.hpp"

namespace crbm {

struct CRBM_API SamplerConfig {
  int gibbs_steps = 30;     ///< per frame (CRBM demo 30, FCRBM release 100); 0: mean-field only
  float init_noise = 0.01f; ///< stddev around the previous frame (CRBM demo 0.01, FCRBM 0.05)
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

/// One-step-ahead prediction (REFERENCE.md, "Evaluation protocol"): for every frame in `frames`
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

}  // namespace crbm
