// Measuring models: one-step-ahead prediction scores and their baselines (previous frame, AR(n)
// by least squares), the prediction report of `crbm predict`, and the side-by-side comparison of
// model types of `crbm compare` (docs/evaluation.md describes the protocol).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "crbm/autoregression.hpp"
#include "crbm/export.hpp"
#include "crbm/model_factory.hpp"
#include "crbm/motion/dataset.hpp"
#include "crbm/sequence_data.hpp"
#include "crbm/training.hpp"

namespace crbm {

/// Errors of predictions against the true frames.
struct PredictionScore {
  double mean_sum_squared = 0;  ///< mean over frames of the sum over dims of squared error
  double rms = 0;               ///< root of the mean over frames and dims of squared error
  std::vector<double> rms_per_dim;
  std::int64_t frames = 0;
};

/// Scores predictions (count x D, row-major) of `frames` against the true rows of `truth`
/// (all frames x D, the host copy of the data).
CRBM_API PredictionScore score_predictions(const std::vector<float>& predicted,
                                           const std::vector<float>& truth, std::int64_t dim,
                                           const std::vector<std::int32_t>& frames);

/// The previous-frame baseline: frame t predicted as frame t - 1.
CRBM_API std::vector<float> previous_frame_predictions(const std::vector<float>& truth,
                                                       std::int64_t dim,
                                                       const std::vector<std::int32_t>& frames);

// ---- the prediction report ---------------------------------------------------------------------

struct PredictionOptions {
  int gibbs_steps = -1;  ///< Gibbs steps of the sampled predictions; -1: the model type's default
  int chains = 10;       ///< chains averaged for the predictive mean
  /// Sequences to fit the AR(n) baseline on (e.g. the training data); first choice.
  std::vector<HostSequence> ar_training;
  /// Else the fit on the training data a model file stores (ModelBundle::ar_coefficients, for
  /// the model's history). Else each sequence is predicted by an AR fitted on the other
  /// sequences, and the row says when a fit has fewer than 10 frames per coefficient of an
  /// output dimension (or the data is one sequence: in-sample).
  std::vector<double> ar_coefficients;
  /// The training sequences with the model's labels, for the row "hiddens at their training
  /// mean" (one Gaussian-visible model; empty: no such row).
  std::vector<HostSequence> training;
};

struct PredictionRow {
  std::string predictor;  ///< e.g. "previous frame", "fcrbm, mean of 10 chains"
  PredictionScore score;
};

struct PredictionReport {
  std::int64_t frames = 0;  ///< frames predicted
  std::int64_t dims = 0;
  std::vector<PredictionRow> rows;
  /// Each dimension's name (predict_data fills them from a model's feature pipeline, e.g.
  /// "Hips.forward", "LeftUpLeg.ex"); empty for feature files. Each row's score has the error
  /// per dimension (PredictionScore::rms_per_dim), whose squares add up to its
  /// mean_sum_squared.
  std::vector<std::string> features;
};

/// `sequences` labelled for a model: with label_dim 0 every label is dropped; else sequence i
/// gets the one-hot label of style `sequence_styles[i]` in `model_styles` (InvalidArgument,
/// naming the model's styles, for a style it does not know).
CRBM_API std::vector<HostSequence> with_model_labels(
    std::vector<HostSequence> sequences, const std::vector<std::string>& sequence_styles,
    const std::vector<std::string>& model_styles, std::int64_t label_dim);

/// One-step prediction of every frame of `sequences` (normalised features, with the model's
/// labels when it takes them) that has the model's full history: the previous frame, AR(n) by
/// least squares (n = the model's history), the model's mean-field step, one chain, the mean of
/// `options.chains` chains and, for one Gaussian-visible model, the autoregressive part alone
/// (predict_autoregressive_part). InvalidArgument when the data does not fit the model or no
/// frame has a full history.
CRBM_API PredictionReport evaluate_prediction(ModelStack& model,
                                              const std::vector<HostSequence>& sequences,
                                              const PredictionOptions& options = {});

/// The report as JSON, as `crbm predict --json` prints it: {"frames": n, "dims": n, "features":
/// [name, ...] (empty for feature files), "results": [{"predictor": name, "mean_sum_squared": x,
/// "rms": x, "rms_per_dim": [x, ...]}, ...]}.
CRBM_API std::string prediction_report_json(const PredictionReport& report);

/// Held-out one-step prediction while a model trains: learning curves and early stopping.
/// Each record() scores the mean-field step (Gibbs steps 0, the model type's initial noise with a
/// fixed seed, so that epochs are comparable) on every validation frame with the model's history,
/// and keeps a host copy of the parameters of the best epoch so far.
class CRBM_API ValidationMonitor {
 public:
  /// `validation`: sequences normalised as the training data and labelled for the model
  /// (with_model_labels). InvalidArgument when they do not fit the model or no frame has its
  /// history. The model must outlive the monitor.
  ValidationMonitor(Model& model, const std::vector<HostSequence>& validation);
  /// The mean over validation frames of the summed squared error of the mean-field step now.
  double score();
  /// score(), added to the curve for `epoch`; keeps the parameters when it is the best so far.
  double record(int epoch);
  /// The best recorded epoch and score (-1 and infinity before the first record).
  int best_epoch() const { return best_epoch_; }
  double best_score() const { return best_score_; }
  /// Records since the best one.
  int records_since_best() const;
  /// Puts the parameters of the best recorded epoch back into the model (InvalidArgument before
  /// any record).
  void restore_best();
  /// (epoch, score) of every record, in order.
  const std::vector<std::pair<int, double>>& curve() const { return curve_; }
  std::int64_t frames() const { return static_cast<std::int64_t>(frames_.size()); }

 private:
  Model& model_;
  SequenceData data_;
  std::vector<std::int32_t> frames_;
  std::vector<float> truth_;
  Tensor out_;
  std::vector<std::pair<int, double>> curve_;
  std::vector<std::vector<float>> best_;
  int best_epoch_ = -1;
  double best_score_;
};

// ---- comparing model types ----------------------------------------------------------------------

/// One budget for every model of a comparison (the defaults: `crbm compare`'s).
struct ComparisonConfig {
  std::vector<std::string> models = {"crbm", "style-crbm", "gated-crbm", "factored-crbm", "fcrbm"};
  int epochs = 40;
  std::int64_t hidden = 150;
  int order = 12;
  std::int64_t factors = 60;
  std::int64_t style_features = 20;
  int cd = 10;
  std::int64_t batch = 50;
  float past_noise = 0.3f;
  float init_scale = 0.1f;
  /// Each model is the mean of its parameters over every step of the last N epochs
  /// (TrainingConfig::average_epochs; 0: the last step's). At most `epochs`.
  int average_epochs = 0;
  std::uint64_t seed = 1;
  std::int64_t frames = 600;  ///< frames generated per style
};

/// Prediction error (mean over frames of the summed squared error), overall and per style.
struct StyleScores {
  double all = 0;
  std::vector<double> per_style;  ///< NaN for a style with no held-out frame
};

struct ComparisonRow {
  std::string name;  ///< model type or baseline
  std::int64_t parameters = 0;
  double train_seconds = 0;
  StyleScores mean_field, chain;  ///< chain: empty per_style for the baselines
  bool styled = false;            ///< the model takes style labels (the last three are set)
  int recognised =
      0;  ///< generated styles the classifier (fitted on the training takes) calls theirs
  double speed_error = 0;      ///< mean relative gap of generated and real horizontal root speed
  double transition_jump = 0;  ///< largest step of a transition / the data's largest step
};

struct ComparisonReport {
  std::vector<std::string> styles;
  std::size_t train_takes = 0, test_takes = 0, test_frames = 0;
  std::vector<ComparisonRow> rows;  ///< previous frame, AR(order), then the models in order
  bool interrupted = false;         ///< the progress callback stopped it (rows so far)
};

/// Called after every epoch of every model (type, report); false stops the comparison.
using ComparisonProgress = std::function<bool(const std::string& model, const EpochReport& report)>;

/// Trains every model type of `config` under one budget on `data` (BVH takes of at least two
/// styles) with the last take of every style that has several held out, and measures each:
/// one-step prediction of the held-out takes beside the baselines, and for the style-aware
/// models how well generated styles can be told apart, their speed and how smoothly a
/// cross-faded transition moves.
CRBM_API ComparisonReport compare_models(Backend& backend, const MotionDataset& data,
                                         const ComparisonConfig& config,
                                         const ComparisonProgress& progress = {});

}  // namespace crbm
