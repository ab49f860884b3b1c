// crbm train: a model of any type on motion (BVH) or feature files, with checkpoints and resume.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "common.hpp"
#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"
#include "crbm/io.hpp"
#include "crbm/model_file.hpp"
#include "crbm/workflow.hpp"
#include "model_setup.hpp"

namespace crbm::cli {
namespace {

int run_train(const ModelOptions& mo, const TrainOptions& to, const DataOptions& dop,
              const std::string& backend_name) {
  check_output_file(to.output);
  install_interrupt_handler();
  auto backend = make_backend(backend_name);
  Backend& be = *backend;
  DataSource source = data_source(dop);
  source.children_in_heading_frame = to.root_children == "heading";
  source.smooth_seconds = to.smooth_data;
  source.feature_scale = parse_feature_scale(to.feature_scale);
  source.root_velocity = parse_root_velocity(to.root_velocity);
  const TrainingData data = load_training_data(source, nullptr, "train_data");
  TrainingRunOptions ro;
  ro.type = mo.type;
  ro.hyperparameters = model_hyperparameters(mo);
  ro.config = training_config(mo.type, to);
  ro.balance = !to.no_balance;
  ro.blend_takes = to.blend_takes;            // TrainingRun checks the data and the model
  ro.root_past_noise = to.root_past_noise;    // TrainingRun checks it
  ro.root_level_noise = to.root_level_noise;  // TrainingRun checks it
  ro.rollout_levels.frames = to.rollout_levels;
  ro.rollout_levels.fraction = to.rollout_fraction;
  ro.rollout_levels.every = to.rollout_every;
  ro.ar_init_least_squares = mo.ar_init == "least-squares";
  ro.resume = to.resume;
  const std::string checkpoint = to.output + ".ckpt";
  if (to.checkpoint_every > 0) ro.checkpoint = checkpoint;
  ro.checkpoint_every = to.checkpoint_every;
  ro.validate_every = to.validate_every;
  ro.early_stop = to.early_stop;
  ro.patience = to.patience;
  if ((to.early_stop || to.patience > 0) && to.validate.empty()) {
    throw InvalidArgument("--early-stop and --patience need held-out data: give --validate FILES");
  }
  // Held-out one-step prediction every --validate-every epochs: the learning curve, and with
  // --early-stop the parameters of the best epoch.
  TrainingData validation;
  if (!to.validate.empty()) {
    DataOptions vd = dop;
    vd.paths = to.validate;
    vd.variable = to.validate_variable;  // empty: test_data, not the training variable
    validation = load_data(vd, data.motion ? &data.dataset.pipeline : nullptr, "test_data");
    ro.validation = &validation;  // TrainingRun refuses data of the other kind
  }
  TrainingRun run(be, data, ro);
  Progress progress(to.quiet || to.json);
  if (ro.root_past_noise) {
    char line[160];
    std::snprintf(line, sizeof line,
                  "past noise: %g on the body root's features (velocity, height, turn, tilt), %g "
                  "on the others",
                  double(*ro.root_past_noise), double(ro.config.past_noise));
    progress.note(line);
  }
  if (ro.root_level_noise) {
    char line[160];
    std::snprintf(line, sizeof line,
                  "level noise: %g on the body root's height and tilt, one draw per training row "
                  "for all its past frames",
                  double(*ro.root_level_noise));
    progress.note(line);
  }
  if (ro.rollout_levels.frames > 0) {
    const TrainingRunOptions::RolloutLevels& r = run.options().rollout_levels;  // resolved
    char line[200];
    std::snprintf(line, sizeof line,
                  "rollout levels: every %d epochs from epoch %d, %g of the rows as rollouts of "
                  "%d frames, whose root level errors shift the true pasts of extra rows",
                  r.every, r.from + 1, r.fraction, r.frames);
    progress.note(line);
  }
  if (ro.blend_takes) {
    progress.note("blended takes: " + run.bundle().info.at("blend_takes") +
                  ", each a pair of styles' takes phase-aligned and averaged, labelled halfway");
  }
  if (const ValidationMonitor* monitor = run.validation()) {
    progress.note("validation: " + std::to_string(monitor->frames()) +
                  " held-out frames, scored every " + std::to_string(to.validate_every) +
                  " epochs (mean-field one-step prediction, summed squared error)");
  }
  RunEpoch last;
  int checkpoint_epoch = 0;
  try {
    last = run.run([&](const RunEpoch& e) {
      progress.epoch(e.stage, e.report);
      if (e.checkpointed) checkpoint_epoch = e.report.epoch;
      if (e.validated) {
        char line[160];
        std::snprintf(line, sizeof line, "validation epoch %d: %.4f (best %.4f at epoch %d)",
                      e.report.epoch, e.validation, e.best_validation, e.best_epoch);
        progress.note(line);
      }
      return !g_interrupted;
    });
  } catch (const TrainingDiverged& e) {
    progress.done();
    // Checkpoints are written only after an epoch that passed the check, so the last is good.
    const std::string kept =
        checkpoint_epoch > 0
            ? "; the last checkpoint, " + checkpoint + " (epoch " +
                  std::to_string(checkpoint_epoch) +
                  "), is intact with finite parameters, though they may already be on the way up: "
                  "train again with a lower --lr-scale, or --resume it with one"
            : (to.resume.empty() ? "; no checkpoint had been written"
                                 : "; " + to.resume + " is unchanged");
    throw TrainingDiverged(std::string(e.what()) + "; " + to.output + " was not written" + kept);
  }
  progress.done();
  if (g_interrupted) {
    std::fprintf(stderr, "crbm: interrupted after epoch %d; %s was not written%s\n", run.epoch(),
                 to.output.c_str(),
                 to.checkpoint_every > 0 ? ("; the last checkpoint is " + checkpoint).c_str() : "");
    return 130;
  }
  const ValidationMonitor* monitor = run.validation();
  if (monitor) {
    char line[200];
    std::snprintf(line, sizeof line, "validation: best %.4f at epoch %d%s%s", monitor->best_score(),
                  monitor->best_epoch(), last.patience_ran_out ? "; stopped by --patience" : "",
                  to.early_stop ? "; the model keeps that epoch's parameters" : "");
    progress.note(line);
  }
  const double best = monitor ? monitor->best_score() : 0;
  const int best_epoch = monitor ? monitor->best_epoch() : 0;
  ModelBundle bundle = run.finish();
  const auto averaged = bundle.info.find("averaged_steps");
  const std::string averaged_steps = averaged == bundle.info.end() ? "0" : averaged->second;
  if (averaged != bundle.info.end()) {
    progress.note("the model is the mean of the parameters over the last " +
                  std::to_string(ro.config.average_epochs) + " epochs (" + averaged_steps +
                  " steps)");
  }
  write_safetensors(to.output, bundle_to_safetensors(bundle));
  if (to.json) {
    std::string validation_json;
    if (!to.validate.empty()) {
      char v[120];
      std::snprintf(v, sizeof v, ", \"validation_best\": %.6f, \"validation_best_epoch\": %d", best,
                    best_epoch);
      validation_json = v;
    }
    std::printf(
        "{\"model\": \"%s\", \"type\": \"%s\", \"epochs\": %d, \"reconstruction_error\": %.6f, "
        "\"seconds\": %.2f, \"backend\": \"%s\", \"averaged_steps\": %s%s}\n",
        json_escape(to.output).c_str(), mo.type.c_str(), last.report.epoch,
        last.report.reconstruction_error, last.report.elapsed_seconds, be.name().c_str(),
        averaged_steps.c_str(), validation_json.c_str());
  } else {
    std::printf("wrote %s (%s, %d epochs, reconstruction error %.4f, %.1f s on %s)\n",
                to.output.c_str(), mo.type.c_str(), last.report.epoch,
                last.report.reconstruction_error, last.report.elapsed_seconds, be.name().c_str());
  }
  return 0;
}

}  // namespace

Runner add_train_command(CLI::App& app, std::string& backend_name) {
  auto mo = std::make_shared<ModelOptions>();
  auto to = std::make_shared<TrainOptions>();
  auto dop = std::make_shared<DataOptions>();
  auto* train = app.add_subcommand(
      "train", "Train a crbm, fcrbm or cdbn on motion (BVH) or feature files (.mat, .csv)");
  train->add_option("--model", mo->type, kModelTypeList)
      ->required()
      ->check(
          CLI::IsMember({"crbm", "style-crbm", "gated-crbm", "factored-crbm", "fcrbm", "cdbn"}));
  dop->add_to(train);
  train->add_option("--hidden", mo->hidden, "Hidden units (crbm/cdbn 150, fcrbm 600)")
      ->check(Positive);
  train->add_option("--order", mo->order, "Frames of history (crbm/cdbn 3, fcrbm 12)")
      ->check(Positive);
  train->add_option("--factors", mo->factors, "fcrbm: factors per interaction (200)")
      ->check(Positive);
  train->add_option("--style-features", mo->style_features, "fcrbm: style features Z (100)")
      ->check(Positive);
  train
      ->add_option("--sharing", mo->sharing,
                   "fcrbm: none, style, style-past, style-past-visible, full")
      ->check(CLI::IsMember({"none", "style", "style-past", "style-past-visible", "full"}));
  train->add_option("--init-scale", mo->init_scale,
                    "fcrbm: weights start as this times N(0,1) (0.01)");
  train->add_flag("--linear-ar", mo->linear_ar,
                  "fcrbm: add an unfactored autoregressive term A beside the factored one");
  train
      ->add_option("--ar-init", mo->ar_init,
                   "random, or least-squares: A and a start at the AR(n) fit of the data")
      ->check(CLI::IsMember({"random", "least-squares"}));
  train->add_option("--hidden2", mo->hidden2, "cdbn: hidden units of layer 2 (150)")
      ->check(Positive);
  train->add_option("--order2", mo->order2, "cdbn: order of layer 2 (3)")->check(Positive);
  train
      ->add_option("--max-gated-mib", mo->max_gated_mib,
                   "gated-crbm: refuse three-way weights above this many MiB (256)")
      ->check(Positive);
  train->add_option("--epochs", to->epochs, "Epochs (crbm/cdbn 2000, fcrbm 200)")->check(Positive);
  train->add_option("--batch", to->batch, "Minibatch size (100)")->check(Positive);
  train->add_option("--cd", to->cd, "CD-k steps (crbm 1, fcrbm 10)")->check(Positive);
  train->add_option("--lr-scale", to->lr_scale, "Multiply every learning rate by this (1)");
  train
      ->add_option("--decay-epochs", to->decay_epochs,
                   "The learning rates fall linearly over the last N epochs (0)")
      ->check(NonNegative);
  train->add_option("--decay-to", to->decay_to, "... to this fraction of their value (0.1)")
      ->check(CLI::Range(0.0, 1.0));
  train
      ->add_option("--average-epochs", to->average_epochs,
                   "The model is the mean of the parameters over every step of the last N epochs "
                   "(0: the last step's)")
      ->check(NonNegative);
  train
      ->add_option("--divergence-retries", to->divergence_retries,
                   "When an epoch diverges (NaN), repeat it from its start at half the learning "
                   "rate, kept from then on; at most N times in the run (3; 0: stop at once)")
      ->check(CLI::Range(0, 30));
  train
      ->add_option("--halved-rate-epochs", to->halved_rate_epochs,
                   "After a divergence the halved rate holds for N epochs, from the epoch "
                   "training went back to, and then the rate returns (0: the rest of the run)")
      ->check(NonNegative);
  train
      ->add_option("--chain-start", to->chain_start,
                   "CD's negative chain starts at the data (as the releases) or the previous-frame")
      ->check(CLI::IsMember({"data", "previous-frame"}));
  train->add_option("--past-noise", to->past_noise,
                    "Noise stddev on the past in training (fcrbm 1, crbm 0)");
  train->add_option("--root-past-noise", to->root_past_noise,
                    "Noise stddev on the past of the body root's six features (its velocity, "
                    "height, turn and tilt) instead of --past-noise (BVH data)");
  train->add_option(
      "--root-level-noise", to->root_level_noise,
      "Noise stddev on the level of the body root's height and tilt in the past: "
      "one draw per training row, the same in all its past frames, so that a drifted "
      "pelvis is not carried forward (BVH data; off by default; 0.15 stops a drift on "
      "bandai2, docs/models.md)");
  train
      ->add_option("--rollout-levels", to->rollout_levels,
                   "Train the body root's level back from the model's own drift: every "
                   "twentieth of the epochs from a fifth of the way (every 10 from epoch 41 of "
                   "200), rollouts of this many frames from 0.2 of the rows; "
                   "each trains the true next frame from its true past shifted by the "
                   "rollout's height and tilt error (BVH data; 0: off, the default; "
                   "docs/models.md)")
      ->check(CLI::Range(0, 100000));
  train
      ->add_option("--rollout-fraction", to->rollout_fraction,
                   "With --rollout-levels: rollouts per refresh, as a fraction of the training "
                   "rows (0.2; fewer cost less training time)")
      ->check(CLI::Range(0.0, 1.0))  // 0: TrainingRun refuses it, with the reason
      ->needs("--rollout-levels");
  train
      ->add_option("--rollout-every", to->rollout_every,
                   "With --rollout-levels: epochs between the rollouts' refreshes (0: a twentieth "
                   "of the epochs, at least 1)")
      ->check(CLI::Range(0, 1000000))
      ->needs("--rollout-levels");
  train
      ->add_option("--root-children", to->root_children,
                   "BVH: measure the rotations of the body root's children (thighs, spine) "
                   "relative to it (local, the releases') or in the heading frame (heading)")
      ->check(CLI::IsMember({"local", "heading"}));
  add_feature_scale_option(train, &to->feature_scale);
  add_root_velocity_option(train, &to->root_velocity);
  train->add_option("--smooth-data", to->smooth_data,
                    "BVH: low-pass each training take first, a Gaussian of this sigma in seconds "
                    "over its features (crbm data smooth; 0: as read)");
  train->add_option("--seed", to->seed, "Seed (1)");
  train->add_option("--checkpoint-every", to->checkpoint_every, "Write OUTPUT.ckpt every N epochs")
      ->check(NonNegative);
  train->add_option("--resume", to->resume, "Continue from a checkpoint")->check(CLI::ExistingFile);
  train->add_flag("--no-balance", to->no_balance, "Do not repeat takes of rarer styles");
  train->add_flag("--blend-takes", to->blend_takes,
                  "BVH, models with labels: train on a 50/50 blend of phase-aligned takes per "
                  "pair of styles too, labelled halfway between the two");
  train->add_option(
      "--validate", to->validate,
      "Held-out data (as --data) scored every --validate-every epochs: one-step prediction");
  train->add_option("--validate-variable", to->validate_variable,
                    "MAT variable of --validate (test_data)");
  train->add_option("--validate-every", to->validate_every, "Epochs between validations (5)")
      ->check(Positive);
  train->add_flag("--early-stop", to->early_stop,
                  "Write the parameters of the best validated epoch, not the last");
  train
      ->add_option("--patience", to->patience,
                   "Stop after this many validations without improvement (0: never)")
      ->check(NonNegative);
  train->add_flag("--quiet", to->quiet, "No progress output");
  train->add_flag("--json", to->json, "Machine-readable result");
  train->add_option("-o,--output", to->output, "Model file to write")->required();
  train->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");
  return
      [=, &backend_name]() -> int { return *train ? run_train(*mo, *to, *dop, backend_name) : -1; };
}

}  // namespace crbm::cli
