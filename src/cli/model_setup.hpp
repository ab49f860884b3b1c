// What the model commands (train, generate, predict, demo) share: the command line's model,
// training and style options, turned into the library's model, training configuration and
// label schedule.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common.hpp"
#include "crbm/backend.hpp"
#include "crbm/generation.hpp"
#include "crbm/model_factory.hpp"
#include "crbm/training.hpp"
#include "crbm/workflow.hpp"

namespace crbm::cli {

struct ModelOptions {
  std::string type;
  std::int64_t hidden = 0;  // 0: the model's default
  int order = 0;
  std::int64_t factors = 0;
  std::int64_t style_features = 0;
  std::string sharing = "style";
  float init_scale = 0;      // 0: default
  std::int64_t hidden2 = 0;  // cdbn layer 2
  int order2 = 0;
  std::int64_t max_gated_mib = 0;  // gated-crbm: the three-way tensor's limit (0: the default)
  bool linear_ar = false;          // fcrbm: the unfactored autoregressive term
  std::string ar_init = "random";  // or "least-squares": A and a start at the AR(n) fit
};

struct TrainOptions {
  int epochs = 0;  // 0: the reference default
  std::int64_t batch = 100;
  int cd = 0;
  float lr_scale = 1;
  int decay_epochs = 0;    // the rates fall linearly over the last N epochs
  float decay_to = 0.1f;   // to this fraction
  int average_epochs = 0;  // the model is the mean of the parameters over the last N epochs
  int divergence_retries = TrainingConfig{}.divergence_retries;  // repeats at half the rate
  int halved_rate_epochs = TrainingConfig{}.halved_rate_epochs;  // for N epochs (0: the rest)
  std::string chain_start = "data";
  float past_noise = -1;                  // -1: the model's default
  std::optional<float> root_past_noise;   // unset: the root's past noise is past_noise
  std::optional<float> root_level_noise;  // unset: no level noise on the root's height and tilt
  int rollout_levels = 0;                 // rollout length in frames; 0: off
  double rollout_fraction = TrainingRunOptions::RolloutLevels{}.fraction;  // rollouts per refresh
  int rollout_every = 0;                // epochs between refreshes; 0: epochs / 20
  std::string root_children = "local";  // or "heading": FeaturePipeline's children frame
  std::string feature_scale = "unit";   // or "kinematic": FeaturePipeline::fit's scale
  std::string root_velocity = "root";   // or "foot": FeaturePipeline's ground velocity
  double smooth_data = 0;               // seconds: the training takes low-passed first
  std::uint64_t seed = 1;
  int checkpoint_every = 0;
  std::string resume;
  bool no_balance = false;
  bool blend_takes = false;
  std::string output;
  bool json = false;
  bool quiet = false;
  std::vector<std::string> validate;  // held-out data scored during training
  std::string validate_variable;      // its MAT variable
  int validate_every = 5;
  bool early_stop = false;
  int patience = 0;
};

/// --style, --blend, --transition (with --crossfade) or --style-values.
struct StyleOptions {
  std::string style, blend, transition, values;
  int crossfade = 30;
  void add_to(CLI::App* app);
};

/// The schedule the options ask for (the first style when none is given; none for a model
/// without labels). InvalidArgument naming the option for a malformed value or unknown style.
LabelSchedule label_schedule(const StyleOptions& o, const std::vector<std::string>& styles,
                             std::int64_t labels);

/// The model type's reference training defaults, overridden by what the options give.
TrainingConfig training_config(const std::string& type, const TrainOptions& t);

/// The model options given, as make_model's hyperparameters (the rest take the type's defaults).
Hyperparameters model_hyperparameters(const ModelOptions& m);

}  // namespace crbm::cli
