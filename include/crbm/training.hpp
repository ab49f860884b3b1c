// The one trainer: CD-k for every model (RBM, CRBM, FCRBM, the layers of a conditional DBN),
// with the reference releases' statistics, per-parameter learning rates, weight decay on
// weights only, the momentum schedule, noise on the past, seeded minibatches, checkpoints.
//
// A CD step runs entirely on the device: gather the minibatch and its history windows by frame
// index, (noise on the past), condition, CD-k, fused momentum updates. It never waits for the
// device; the epoch's reconstruction error is one scalar read at the end of the epoch.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "crbm/conditional_dbn.hpp"
#include "crbm/model.hpp"
#include "crbm/sequence_data.hpp"

namespace crbm {

/// Where CD's negative chain starts.
enum class ChainStart {
  kData,           ///< the sampled hiddens of the data frame (CD as the releases do it)
  kPreviousFrame,  ///< the frame before it, as generation starts each frame: the model learns
                   ///< to move from there to the data, and its hiddens cannot copy the frame
};
/// "data" or "previous-frame"; and back (InvalidArgument listing the choices).
CRBM_API const char* chain_start_name(ChainStart start);
CRBM_API ChainStart parse_chain_start(const std::string& name);

struct CRBM_API TrainingConfig {
  int epochs = 2000;
  std::int64_t batch_size = 100;
  int cd_steps = 1;            ///< k of CD-k
  float weight_decay = 2e-4f;  ///< on parameters with decay (weights), never biases
  float momentum = 0.9f;       ///< after the first momentum_delay epochs
  int momentum_delay = 5;      ///< epochs with momentum 0
  float past_noise = 0.0f;     ///< stddev of Gaussian noise added to the past in training
  /// When not empty, the stddev of that noise per frame dimension (one value per visible unit,
  /// applied to the dimension in every past frame), replacing past_noise; e.g. another noise on
  /// the body root's features (TrainingRunOptions::root_past_noise).
  std::vector<float> past_noise_per_dim;
  /// When not empty, the stddev per frame dimension (one value per visible unit; 0 leaves a
  /// dimension alone) of a second noise on the past: one draw per training row and dimension,
  /// added to that dimension in every past frame alike. It shifts the past's level rather than
  /// jittering it, so the model learns not to carry a displaced level forward (a slow drift in
  /// generation, e.g. of the body root's tilt: TrainingRunOptions::root_level_noise).
  std::vector<float> past_offset_noise_per_dim;
  float learning_rate_scale = 1.0f;  ///< multiplies every parameter's learning rate
  /// Over the last rate_decay_epochs epochs the rates fall linearly, epoch by epoch, to
  /// final_rate_fraction of their value in the last epoch (0: constant rates, the releases').
  int rate_decay_epochs = 0;
  float final_rate_fraction = 0.1f;
  /// Over the last average_epochs epochs the trainer keeps the running mean of the parameters
  /// after every step (Polyak-Ruppert averaging); after the last epoch the model's parameters
  /// are that mean (0: the last step's parameters, as the releases).
  int average_epochs = 0;
  /// When an epoch ends with a non-finite reconstruction error or parameter (CD on Gaussian
  /// visibles can run away within a dozen steps once its negative chain leaves the data), the
  /// trainer goes back to the start of the epoch before it (parameters, increments, running
  /// mean; the diverged epoch's own start for the first epoch) and trains on from there at half
  /// the learning rate, which then stays for the rest of the run; at most this many times in a
  /// run, and then throws TrainingDiverged. Going back two epochs' starts rather than one: a
  /// run-away that begins in an epoch's last steps overflows only in the next. 0: throw at the
  /// first, as the releases stop; the trainer then keeps no copies (which otherwise cost device
  /// memory for the parameters and increments twice more). A run that never diverges is bit for
  /// bit the same either way.
  int divergence_retries = 3;
  /// After a divergence, the halved rate holds for this many epochs, counted from the epoch
  /// training went back to, and then the rate before it returns (the increments rescaled with
  /// the rate, as at the halving); halvings whose epochs overlap stack. 0: the halved rate
  /// stays for the rest of the run. A run that never diverges is the same either way.
  int halved_rate_epochs = 0;
  ChainStart chain_start = ChainStart::kData;  ///< where the negative chain starts
  std::uint64_t seed = 1;                      ///< minibatch order and every random draw

  /// Taylor's CRBM demo: 2000 epochs, batch 100, CD-1, decay 2e-4, momentum 0 then 0.9.
  static TrainingConfig crbm_demo();
  /// Taylor & Hinton's FCRBM release: 200 epochs, batch 100, CD-10, unit noise on the past.
  static TrainingConfig fcrbm_release();
  /// The reference defaults for a model type: fcrbm_release() for the factored models (fcrbm,
  /// factored-crbm), crbm_demo() for the others (crbm, style-crbm, gated-crbm, cdbn, rbm).
  static TrainingConfig for_model(const std::string& type);
  /// The factor on every learning rate in 0-based epoch `epoch` (1 before the decay starts).
  float rate_factor(int epoch) const;
  /// The 0-based epoch whose steps the running mean starts with (epochs - average_epochs).
  int average_start() const { return epochs - average_epochs; }
  /// The halvings after divergences in effect in 0-based epoch `epoch`, given the 1-based
  /// epochs they run from (TrainingState::rate_halved_at): those at or before it, and with
  /// halved_rate_epochs > 0 only those whose epochs have not run out. Epoch e runs at
  /// 2^-halvings_in(e, ...) of the rate set.
  int halvings_in(int epoch, const std::vector<int>& rate_halved_at) const;
  /// Throws InvalidArgument naming the first bad field.
  void validate() const;
};

/// The map from past offset draws to the past (TrainingConfig::past_offset_noise_per_dim): one
/// row per dimension with a stddev > 0, in order, holding that stddev at the dimension in each
/// of the `order` past frames (frame k's dimension j at column k * D + j) and zeros elsewhere, so
/// that N(0, 1) draws (rows x M) times the map is one offset per row and dimension, the same in
/// every past frame. M x (order * D) values, row-major; empty when no stddev is > 0.
CRBM_API std::vector<float> past_offset_map(const std::vector<float>& stddev_per_dim, int order);

/// Everything training has added beside the parameters, as host values: with the model's
/// parameters it lets training stop and continue exactly as the uninterrupted run would have.
/// io.hpp stores it in checkpoints and model files (save_checkpoint, put_training_state).
struct TrainingState {
  /// One parameter's values: its momentum increment, or its running mean.
  struct Increment {
    std::string name;  ///< the parameter's name (Model::parameters())
    std::int64_t rows = 0, cols = 0;
    std::vector<float> values;  ///< rows x cols
  };
  int epoch = 0;                      ///< epochs finished
  std::uint64_t seed = 1;             ///< the TrainingConfig::seed it ran with
  float learning_rate_scale = 1;      ///< the rate scale its increments were made with
  std::vector<Increment> increments;  ///< one per parameter
  /// Parameter averaging (TrainingConfig::average_epochs): the steps in the running mean so far
  /// (0: none), the 0-based epoch it started with, and the mean of each parameter.
  std::int64_t averaged_steps = 0;
  int average_start = 0;
  std::vector<Increment> averages;
  /// The 1-based epochs from which the learning rate was halved after a divergence
  /// (TrainingConfig::divergence_retries), in order: 1-based epoch e runs at
  /// learning_rate_scale times 2^-(the entries <= e; with TrainingConfig::halved_rate_epochs
  /// = W > 0, only the entries h with e < h + W): TrainingConfig::halvings_in.
  std::vector<int> rate_halved_at;
  /// The TrainingConfig::halved_rate_epochs those halvings ran with (0: each for the rest of the
  /// run; files without it were written so). Trainer::restore refuses another value when
  /// rate_halved_at is not empty: it would change the rate of the epochs already run.
  int halved_rate_epochs = 0;
  /// With divergence repeats: the start of the last epoch run (0-based epoch - 1), which a
  /// divergence in the next epoch goes back to: each parameter's value and increment (in units
  /// of the rate of the epoch before it, as `increments` are in units of the last epoch's), and
  /// the running mean with its step count. Empty when none is kept.
  std::vector<Increment> previous_values, previous_increments, previous_averages;
  std::int64_t previous_averaged_steps = 0;
  /// The extra rows trained after each epoch's regular ones (Trainer::set_extra_rows): the
  /// frames they predict, the dimensions their pasts are shifted on and the shifts (one row of
  /// extra_dims.size() values per frame). Empty when there are none.
  std::vector<std::int32_t> extra_frames;
  std::vector<int> extra_dims;
  std::vector<float> extra_offsets;
};

/// What the trainer reports after each epoch.
struct EpochReport {
  int epoch = 0;                    ///< 1-based epoch just finished
  int epochs = 0;                   ///< epochs planned
  double reconstruction_error = 0;  ///< mean over frames of |v - v_neg|^2 after the first step
  double parameter_norm = 0;        ///< sqrt of the sum of squares of every parameter
  double seconds = 0;               ///< this epoch
  double elapsed_seconds = 0;       ///< since run() started
  std::int64_t batches = 0;
  std::int64_t frames = 0;      ///< regular rows trained (reconstruction_error is their mean)
  std::int64_t extra_rows = 0;  ///< rows trained after them (Trainer::set_extra_rows)
  /// After the last epoch with TrainingConfig::average_epochs: the model's parameters are now the
  /// mean over this many steps (parameter_norm is theirs); 0 otherwise.
  std::int64_t averaged_steps = 0;
  /// Times this epoch diverged and training went back (to the epoch before's start) at half the
  /// rate before the epoch finished (0: it did not).
  int repeats = 0;
  /// With repeats: the 1-based epoch whose start training went back to, the last time.
  int repeated_from = 0;
  /// Times the run's learning rate has been halved so far (TrainingConfig::divergence_retries).
  int rate_halvings = 0;
  /// The fraction of the rate set this epoch ran at (2^-halvings in effect; 1 when none).
  double rate_fraction = 1;
  /// With repeats and TrainingConfig::halved_rate_epochs > 0: the last 1-based epoch of the
  /// last halving (the rate before it returns in the next); 0 otherwise, or when the halving
  /// holds to the run's last epoch.
  int halved_until = 0;
};

/// The warning for an epoch that went back after a divergence (EpochReport::repeats > 0), as the
/// CLI prints it and Python raises it: "`what` epoch E diverged (NaN or Inf): training went back
/// to the start of epoch F and on from there at half the learning rate[ until epoch U][ (K
/// times)]; the run goes on at X of the rate set". Empty when the epoch did not go back.
CRBM_API std::string divergence_warning(const std::string& what, const EpochReport& report);

/// Called after every epoch; return false to stop (e.g. on Ctrl-C).
using EpochCallback = std::function<bool(const EpochReport&)>;

/// CD-k workspaces for batches of up to `rows` frames (allocated once).
struct CRBM_API CdWorkspace {
  CdWorkspace(Backend& backend, const Model& model, std::int64_t rows);
  Tensor visible, past, labels, negative, start, h_prob, h_sample, error, error_sum;
  std::int64_t rows;
};

/// One CD-k gradient on `batch`: writes every parameter's gradient (data minus model
/// statistics, divided by the batch size) and adds |v - v_neg(1)|^2 to ws.error_sum.
/// Negative phase: the first step starts from sampled positive hiddens (or, when `chain_start`
/// is given, B x D, from hiddens sampled given those visibles, e.g. each row's previous frame),
/// intermediate steps sample, the last uses probabilities; visibles are always mean-field.
CRBM_API void contrastive_divergence(Model& model, const Batch& batch, int k, Rng& rng,
                                     CdWorkspace& ws, const Tensor& chain_start = Tensor());

class CRBM_API Trainer {
 public:
  /// Trains `model` on the valid frames (full history) of `data`. `frames` may list frames to use
  /// (with repeats, e.g. for style balancing); empty: every valid frame. The model and the data
  /// must outlive the trainer (it keeps references).
  Trainer(Model& model, const SequenceData& data, const TrainingConfig& config,
          std::vector<std::int32_t> frames = {});

  /// Runs the remaining epochs, calling `callback` after each; returns the last report.
  EpochReport run(const EpochCallback& callback = {});
  /// Trains the next epoch; after a divergence, goes back and trains again at half the rate
  /// (TrainingConfig::divergence_retries) before it returns, or throws TrainingDiverged.
  EpochReport train_epoch();
  /// Epochs finished so far.
  int epoch() const { return epoch_; }
  /// Steps in the running mean of the parameters so far (TrainingConfig::average_epochs).
  std::int64_t averaged_steps() const { return averaged_steps_; }
  const TrainingConfig& config() const { return config_; }
  /// The 1-based epochs the rate was halved from after divergences
  /// (TrainingState::rate_halved_at).
  const std::vector<int>& rate_halved_at() const { return rate_halved_at_; }
  Model& model() { return model_; }
  const Model& model() const { return model_; }

  /// Rows trained after each epoch's regular ones from the next epoch on, until replaced (an
  /// empty `frames` removes them): row i predicts data frame frames[i] (which must have a full
  /// history in its sequence) from its true past shifted, alike in every past frame, by
  /// offsets[i * dims.size() + j] on dimension dims[j] (ascending, each < D), with the config's
  /// past noise on top, as a regular row gets it. E.g. the root's level errors that the model's
  /// own rollouts make (TrainingRunOptions::rollout_levels). They are part of state(). Every
  /// check runs before anything changes: InvalidArgument for a frame without a history, a
  /// dimension out of range or out of order, offsets of the wrong count or not finite.
  void set_extra_rows(std::vector<std::int32_t> frames, std::vector<int> dims,
                      std::vector<float> offsets);
  /// The regular rows' frames (each epoch trains them in a new order).
  const std::vector<std::int32_t>& frames() const { return frames_; }
  /// The frames of the extra rows (set_extra_rows).
  const std::vector<std::int32_t>& extra_frames() const { return extra_frames_; }

  /// The training state now (downloads the increments).
  TrainingState state() const;
  /// Continues from `state` (the parameters are restored separately, e.g. by load_checkpoint):
  /// the epoch, every increment, the rate halvings after divergences and, inside the averaging
  /// window, the running mean; increments made at another learning-rate scale are rescaled to
  /// this one. Training then continues
  /// exactly as the uninterrupted run would have (same seed, same result). InvalidArgument when
  /// an increment is missing or has another shape, or when the state is inside this config's
  /// averaging window without the running mean from the window's start; every check runs
  /// before anything is restored, so a refused state leaves the trainer as it was.
  void restore(const TrainingState& state);

 private:
  // One minibatch: rows [first, first + count) of this epoch's order, or of the extra rows.
  void step(std::int64_t first, std::int64_t count, Rng& rng, float momentum, float rate_factor,
            bool extra = false);
  void accumulate_average();
  // One pass over the epoch's minibatches; the report's error and norm may be non-finite.
  EpochReport run_epoch();
  // The start of a 0-based epoch (-1: none kept): each parameter's value and increment, and the
  // running mean with its step count. With divergence_retries > 0 the trainer keeps the starts
  // of the epoch it runs and of the one before, at [epoch % 2]: a run-away can begin in the last
  // steps of one epoch and overflow only in the next.
  struct EpochStart {
    int epoch = -1;
    std::vector<Tensor> values, increments, average;
    std::int64_t averaged_steps = 0;
  };
  // Within each minibatch of `frames`, the rows ordered by label key (stably) when the model
  // groups rows by label (label_key_); returns where each minibatch's label runs begin (empty
  // otherwise) and, in `moved`, each row's index before.
  std::vector<std::vector<std::int64_t>> order_by_label(
      std::vector<std::int32_t>& frames, std::vector<std::size_t>* moved = nullptr) const;
  void check_extra_rows(const std::vector<std::int32_t>& frames, const std::vector<int>& dims,
                        const std::vector<float>& offsets) const;
  void apply_extra_rows(std::vector<std::int32_t> frames, std::vector<int> dims,
                        std::vector<float> offsets);
  bool keeps_starts() const;
  void keep_epoch_start();               // now, as the start of epoch_
  void go_back_to(const EpochStart& s);  // the parameters, increments, mean and epoch of s
  void allocate_average(std::vector<Tensor>& list) const;
  Model& model_;
  const SequenceData& data_;
  TrainingConfig config_;
  std::vector<std::int32_t> frames_;
  // Per frame of the data, the id of its label vector, when the model groups rows by label
  // (Model::groups_rows_by_label); empty otherwise. Each minibatch's rows are then ordered by it
  // (stably, so the order still depends only on seed and epoch), and batch_groups_ holds where
  // each minibatch's runs begin.
  std::vector<std::int32_t> label_key_;
  std::vector<std::vector<std::int64_t>> batch_groups_;
  Tensor order_;   // this epoch's minibatch order (device, i32)
  Tensor health_;  // 3 x 1: the epoch's error sum, the parameters' sum of squares, scratch
  // With past_noise_per_dim: each past value's noise stddev (batch x order * D) and the draws.
  Tensor past_noise_std_, past_noise_draw_;
  // With past_offset_noise_per_dim: M x (order * D), row i holding the stddev of the i-th noisy
  // dimension at that dimension in every past frame, and the N(0, 1) draws (batch x M), whose
  // product is each row's offset.
  Tensor past_offset_map_, past_offset_draw_;
  // The extra rows (set_extra_rows), ordered by label key when the model groups rows by label:
  // their frames (host and device, i32), dimensions, offsets (host; device count x M) and the
  // M x (order * D) map that spreads an offset over the past frames; extra_groups_ as
  // batch_groups_.
  std::vector<std::int32_t> extra_frames_;
  std::vector<int> extra_dims_;
  std::vector<float> extra_offsets_;
  Tensor extra_index_, extra_offset_rows_, extra_map_;
  std::vector<std::vector<std::int64_t>> extra_groups_;
  CdWorkspace ws_;
  int epoch_ = 0;
  std::vector<Tensor> average_;  // the running mean of each parameter, once averaging has begun
  std::int64_t averaged_steps_ = 0;
  std::vector<int> rate_halved_at_;
  EpochStart starts_[2];
};

/// Trains a conditional DBN greedily, layer by layer, with the one Trainer, epoch by epoch:
/// layer 1 on `data`, each layer above on the filtered hidden probabilities of the layer below
/// (ConditionalDbn::filter), config.epochs epochs each. config.past_noise_per_dim and
/// past_offset_noise_per_dim, when set, are for layer 1 (the data's dimensions); the layers above
/// take config.past_noise and no offset noise. The DBN and the data must outlive it.
class CRBM_API DbnTrainer {
 public:
  DbnTrainer(ConditionalDbn& dbn, const SequenceData& data, const TrainingConfig& config);
  ~DbnTrainer();
  /// Every layer has had its epochs.
  bool finished() const { return !trainer_; }
  /// The 0-based layer the next epoch trains (the last layer once finished).
  std::size_t layer() const { return layer_; }
  /// Trains the next epoch of the current layer, and after its last epoch filters the data for
  /// the layer above. InvalidArgument once finished.
  EpochReport train_epoch();

 private:
  ConditionalDbn& dbn_;
  const SequenceData& data_;
  TrainingConfig config_;
  SequenceData filtered_;  // the input of layers above the first
  std::unique_ptr<Trainer> trainer_;
  std::size_t layer_ = 0;
};

/// Trains a conditional DBN to the end with a DbnTrainer: callback(layer, report) after every
/// epoch (elapsed_seconds since the start); false stops.
CRBM_API void train_dbn(ConditionalDbn& dbn, const SequenceData& data, const TrainingConfig& config,
                        const std::function<bool(std::size_t, const EpochReport&)>& callback = {});

}  // namespace crbm
