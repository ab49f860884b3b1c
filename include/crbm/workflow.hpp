// Training a model from data, end to end, as every front end does it (`crbm train`, `crbm demo`,
// the Python module): a fresh model (or one resumed from a checkpoint), the AR(n) fit of the data
// (stored for `crbm predict`, and optionally where the autoregressive weights start), style
// balancing, CD-k epoch by epoch, checkpoints, held-out validation with early stopping, and at
// the end the model file's contents: the model with its pipeline, styles, seed histories and
// training record. The front ends only parse options, show progress and decide when to stop.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "crbm/evaluation.hpp"
#include "crbm/generation.hpp"
#include "crbm/model_factory.hpp"
#include "crbm/model_file.hpp"
#include "crbm/motion/training_data.hpp"
#include "crbm/training.hpp"

namespace crbm {

struct CRBM_API TrainingRunOptions {
  /// The model type (model_types()); with `resume`, the type the file must hold.
  std::string type;
  /// Hyperparameters as make_model takes them (keys left out take the type's defaults);
  /// "visible" and "labels" come from the data and "seed" from config.seed when left out.
  /// Ignored with `resume` (the file's are kept).
  Hyperparameters hyperparameters;
  /// The training configuration: start from TrainingConfig::for_model(type).
  TrainingConfig config;
  /// When set, the stddev of the training noise on the past of the body root's features
  /// (FeaturePipeline::root_dims) instead of config.past_noise, which the other dimensions keep
  /// (TrainingConfig::past_noise_per_dim). Finite and >= 0; BVH data only (for a cdbn, its first
  /// layer).
  std::optional<float> root_past_noise;
  /// When set, the stddev of a level noise on the past of the body root's height and tilt
  /// (FeaturePipeline::root_level_dims, TrainingConfig::past_offset_noise_per_dim): one draw per
  /// training row and dimension, the same in all the row's past frames. Finite and >= 0; BVH
  /// data only (for a cdbn, its first layer). Info key "root_level_noise".
  std::optional<float> root_level_noise;
  /// Rollout levels: the model learns to pull back the drift of the body root's level that its
  /// own generation makes. From epoch `from` (0-based) on, every `every` epochs, it generates
  /// `frames` frames from each of `fraction` x (the training rows) true histories drawn at
  /// random (the generation's sampler with `gibbs_steps` per frame: rollout_offsets). Until the
  /// next such refresh, each rollout trains one extra row per epoch (Trainer::set_extra_rows):
  /// the true frame that follows it, from its true past shifted on the root's height and tilt
  /// (FeaturePipeline::root_level_dims) by the rollout's mean error there over its last n
  /// frames. The gait's phase in the past stays the data's: only its level is the model's.
  /// frames = 0: off. BVH data only; not for cdbn. Info key "rollout_levels".
  struct RolloutLevels {
    int frames = 0;         ///< the rollout's length (> 0 turns it on)
    double fraction = 0.2;  ///< rollouts per refresh, as a fraction of the training rows
    int every = 0;          ///< epochs between refreshes (0: epochs / 20, at least 1)
    int from = -1;          ///< the first refresh, before this 0-based epoch (-1: epochs / 5)
    int gibbs_steps = 10;   ///< per generated frame
    float clip = 3;         ///< the largest |shift|, in the features' units
  };
  RolloutLevels rollout_levels;
  /// Repeat takes of rarer styles so that every style trains on about as many frames.
  bool balance = true;
  /// Train on 50/50 blends of two styles' takes too: one phase-aligned blend per pair of
  /// styles (MotionDataset::blended_sequences), labelled halfway between the two, its frames
  /// added once each after the (balanced) takes' frames. The pipeline, the AR(n) fit and the
  /// seed histories stay the takes' own; rollout levels (above) start in the blends too, as in
  /// any training sequence. BVH data with two or more styles and a model with labels only. Info
  /// key "blend_takes" (how many blends and frames).
  bool blend_takes = false;
  /// The unfactored autoregressive weights (and the visible biases) start at the AR(n)
  /// least-squares fit of the data: crbm, style-crbm, gated-crbm, and fcrbm with
  /// "linear_autoregression"; a new model only.
  bool ar_init_least_squares = false;
  /// A checkpoint (or model file) to continue from: parameters, epoch and momentum.
  std::string resume;
  /// Written every `checkpoint_every` epochs (0: never) as a checkpoint. Not for cdbn.
  std::string checkpoint;
  int checkpoint_every = 0;
  /// Held-out data, loaded as the training data (with its pipeline), scored every
  /// `validate_every` epochs and after the last (one-step mean-field prediction); not for cdbn.
  /// Read in the constructor only.
  const TrainingData* validation = nullptr;
  int validate_every = 5;
  /// Keep the parameters of the best validated epoch rather than the last.
  bool early_stop = false;
  /// Stop after this many validations without improvement (0: never).
  int patience = 0;

  /// The reference defaults for a model type: TrainingConfig::for_model(type), the type's
  /// default hyperparameters, style balancing.
  static TrainingRunOptions for_model(const std::string& type);
  /// The quick preset of `crbm demo` and examples/python/style_walk.py: a small FCRBM (150
  /// hiddens, order 6, 60 factors, 20 style features, weights starting at 0.1 N(0,1)) trained
  /// with CD-3 on minibatches of 50 and the release's unit noise on the past, seed 1.
  static TrainingRunOptions quick_fcrbm(int epochs = 100);
};

/// Sets one setting of a training given by name as text (the C API's settings string and the
/// Python module's keywords use these names):
///   - of TrainingConfig: epochs, batch_size, cd_steps, weight_decay, momentum, momentum_delay,
///     past_noise, learning_rate_scale, rate_decay_epochs, final_rate_fraction, average_epochs,
///     divergence_retries, halved_rate_epochs, chain_start (data or previous-frame), seed;
///   - of the run: balance, blend_takes, ar_init (random or least-squares), root_past_noise,
///     root_level_noise, rollout_levels, rollout_fraction, rollout_every, resume, checkpoint,
///     checkpoint_every, validate_every, early_stop, patience;
///   - of the data, into `source` (InvalidArgument without one): feature_scale, root_velocity,
///     root_children (local or heading), smooth_data, labels_csv (`--labels`: `labels` names
///     the model's label count), label_pattern, fps, variable (of a MAT file): set_data_setting's;
///   - any other name is a hyperparameter of the model (make_model refuses one the type lacks).
/// Numbers are decimal text, bools 1/true/yes or 0/false/no. InvalidArgument naming the setting
/// for a value that does not parse; range checks are TrainingConfig::validate's and
/// TrainingRun's, which see the whole configuration.
CRBM_API void set_training_setting(TrainingRunOptions& options, const std::string& name,
                                   const std::string& value, DataSource* source = nullptr);
/// Sets one of the data's settings above (`crbm train`'s option names with `_` for `-`, but
/// labels_csv for `--labels`) into `source`; InvalidArgument listing them for another name. The
/// Python module's load_data sets its keywords through it.
CRBM_API void set_data_setting(DataSource& source, const std::string& name,
                               const std::string& value);
/// The names set_training_setting knows (without the data's unless `with_data`), sorted.
CRBM_API std::vector<std::string> training_setting_names(bool with_data = true);

/// The rollouts of TrainingRunOptions::rollout_levels. `count` starts drawn (with repeats, from
/// `seed`) among the frames of `data` that have the model's history and `frames` more frames in
/// their sequence; from each start's true history the model generates `frames` frames with the
/// sampler of `config` and the data's labels of those frames. Per rollout: the frame after it
/// (`frames[i]`, start + frames) and, on each of `dims` (ascending), the mean over the rollout's
/// last order frames of the rollout minus the true frames there, clipped to +-clip (a
/// non-finite mean gives 0): offsets[i * dims.size() + j]. InvalidArgument when no frame has
/// room, for a model without history, or a bad count, length, clip or dimension.
struct RolloutOffsets {
  std::vector<std::int32_t> frames;
  std::vector<float> offsets;
};
CRBM_API RolloutOffsets rollout_offsets(Model& model, const SequenceData& data,
                                        const std::vector<int>& dims, int frames,
                                        std::int64_t count, const SamplerConfig& config, float clip,
                                        std::uint64_t seed);

/// What one epoch of a run did.
struct RunEpoch {
  EpochReport report;          ///< elapsed_seconds counts from the run's first epoch
  std::size_t layer = 0;       ///< the 0-based layer trained (cdbn), else 0
  std::string stage;           ///< the model type, or "layer <i>" for a cdbn
  bool checkpointed = false;   ///< the checkpoint was written after this epoch
  bool validated = false;      ///< the held-out data was scored after this epoch
  double validation = 0;       ///< that score (when validated)
  double best_validation = 0;  ///< the best so far and its epoch (when validated)
  int best_epoch = -1;
  bool patience_ran_out = false;  ///< the run stops here (`patience`)
};

class CRBM_API TrainingRun {
 public:
  /// A fresh model of options.type for `data` (or the one `resume` holds) on `backend`, ready to
  /// train. InvalidArgument naming the setting for a bad type, hyperparameter or configuration,
  /// a labelled type without labels in the data, a setting the type does not support, or
  /// validation data that does not match; FormatError for a damaged `resume` file. The backend
  /// must outlive the run.
  TrainingRun(Backend& backend, const TrainingData& data, TrainingRunOptions options);
  ~TrainingRun();
  TrainingRun(const TrainingRun&) = delete;
  TrainingRun& operator=(const TrainingRun&) = delete;

  const TrainingRunOptions& options() const;
  /// Epochs finished so far (of the current layer, for a cdbn) and planned.
  int epoch() const;
  int epochs() const;
  /// Every epoch has run, or `patience` ran out.
  bool finished() const;
  /// Trains the next epoch (writing the checkpoint and validating when due). InvalidArgument
  /// once finished; TrainingDiverged when the model diverged (the run is then unusable).
  RunEpoch train_epoch();
  /// Trains until finished, calling `callback` after every epoch; false stops early (the run can
  /// continue later). Returns the last epoch's record.
  RunEpoch run(const std::function<bool(const RunEpoch&)>& callback = {});
  /// Writes the model and its training state now as a checkpoint (`crbm train --resume` and
  /// TrainingRunOptions::resume continue from it). InvalidArgument for a cdbn.
  void save_checkpoint(const std::string& path);
  /// The model as trained so far (its styles and pipeline set; seeds and the training record
  /// are added by finish()).
  ModelBundle& bundle();
  /// The held-out scores (nullptr without validation data).
  const ValidationMonitor* validation() const;

  /// Ends the run (also before finished(): the epochs so far count) and returns the model
  /// file's contents: with early_stop the best validated parameters, the seed histories, the
  /// AR(n) coefficients and info "epochs", "data", "frame_time", "validation_curve" and
  /// "validation_best_epoch". The run is then spent (InvalidArgument on further use).
  ModelBundle finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// `crbm predict`: one-step prediction of `data` (loaded with the model's pipeline, or feature
/// files for a model trained on them) beside the previous-frame and AR(n) baselines, the data's
/// styles mapped onto the model's labels. With `ar_data` the AR(n) baseline is fitted on it (and
/// the row "hiddens at their training mean" added), else the fit the model file stores is used.
/// InvalidArgument when the data is of the other kind, has another dimension, or a style the
/// model does not know.
CRBM_API PredictionReport predict_data(ModelBundle& model, const TrainingData& data,
                                       PredictionOptions options = {},
                                       const TrainingData* ar_data = nullptr);

}  // namespace crbm
