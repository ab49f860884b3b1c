// Reproduces the reference one-step prediction benchmark: a CRBM (order 3, 150 hidden units,
// CD-1, the demo's defaults) trained on MIT normal walking (mit_mocap.mat train_data), scored on
// test_data beside the previous-frame and AR(3) baselines.
//
//   example_mit_prediction [--data mit_mocap.mat] [--epochs N] [--chains K] [--seed S]
//                          [--require-beats-baselines]
#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "crbm/conditional_rbm.hpp"
#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"
#include "crbm/generation.hpp"
#include "crbm/motion/feature_files.hpp"
#include "crbm/registry.hpp"
#include "crbm/training.hpp"
#include "shared_data.hpp"

int main(int argc, char** argv) {
  std::string path = crbm::shared_data_dir() + "/mit-normal-walk/mit_mocap.mat";
  int epochs = 200, chains = 10;
  std::uint64_t seed = 1;
  bool require = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc)
      path = argv[++i];
    else if (a == "--epochs" && i + 1 < argc)
      epochs = std::atoi(argv[++i]);
    else if (a == "--chains" && i + 1 < argc)
      chains = std::max(1, std::atoi(argv[++i]));
    else if (a == "--seed" && i + 1 < argc)
      seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--require-beats-baselines")
      require = true;
    else {
      std::fprintf(stderr,
                   "usage: %s [--data mit_mocap.mat] [--epochs N] [--chains K] [--seed S] "
                   "[--require-beats-baselines]\n",
                   argv[0]);
      return 1;
    }
  }
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    std::printf("CRBM_SKIP: %s not found (set CRBM_DATA_DIR or --data)\n", path.c_str());
    return 0;
  }
  try {
    auto backend = crbm::create_backend_from_env();
    crbm::Backend& be = *backend;
    const auto train = crbm::read_mat_sequences(path, "train_data");
    const auto test = crbm::read_mat_sequences(path, "test_data");
    const crbm::SequenceData train_data = crbm::upload_sequences(be, train);
    const crbm::SequenceData test_data = crbm::upload_sequences(be, test);

    crbm::CrbmConfig config;  // the demo: order 3, 150 hidden units, lr 1e-3
    config.visible = train_data.dim();
    config.seed = seed;
    crbm::ConditionalRbm model(be, config);
    crbm::TrainingConfig training = crbm::TrainingConfig::crbm_demo();
    training.epochs = epochs;
    training.seed = seed;
    crbm::Trainer trainer(model, train_data, training);
    std::printf(
        "MIT normal walk: %zu training chunks (%ld frames), %zu test chunks, %ld dims; "
        "backend %s\n",
        train.size(), long(train_data.total_frames()), test.size(), long(train_data.dim()),
        be.name().c_str());
    const crbm::EpochReport last = trainer.run([&](const crbm::EpochReport& r) {
      if (r.epoch == 1 || r.epoch % 50 == 0 || r.epoch == r.epochs) {
        std::printf("  epoch %4d/%d  reconstruction error %.4f  (%.2f s)\n", r.epoch, r.epochs,
                    r.reconstruction_error, r.elapsed_seconds);
      }
      return true;
    });
    (void)last;

    const auto frames = test_data.valid_frames(model.order());
    const auto truth = be.download(test_data.frames);
    const std::int64_t d = test_data.dim();
    crbm::Tensor out = be.alloc(static_cast<std::int64_t>(frames.size()), d);
    const auto run = [&](int gibbs, std::uint64_t s) {
      crbm::SamplerConfig sc = crbm::SamplerConfig::for_model("crbm");
      sc.gibbs_steps = gibbs;
      sc.seed = s;
      crbm::predict_frames({&model}, test_data, frames, sc, out);
      return be.download(out);
    };
    const auto mean_field = crbm::score_predictions(run(0, 1), truth, d, frames);
    const auto one_chain = crbm::score_predictions(run(30, 1), truth, d, frames);
    std::vector<float> average(frames.size() * static_cast<std::size_t>(d), 0.0f);
    for (int c = 0; c < chains; ++c) {
      const auto p = run(30, 100 + static_cast<std::uint64_t>(c));
      for (std::size_t i = 0; i < p.size(); ++i) average[i] += p[i] / float(chains);
    }
    const auto predictive_mean = crbm::score_predictions(average, truth, d, frames);
    const auto previous = crbm::score_predictions(
        crbm::previous_frame_predictions(truth, d, frames), truth, d, frames);
    const crbm::AutoregressiveBaseline ar(train, model.order());
    const auto ar_score = crbm::score_predictions(ar.predict(truth, frames), truth, d, frames);

    std::printf("\none-step prediction on test_data (%ld frames), after %d epochs:\n",
                long(frames.size()), epochs);
    std::printf("  %-42s %10s %10s\n", "predictor", "sum sq/fr", "rms/dim");
    const auto row = [](const char* name, const crbm::PredictionScore& s) {
      std::printf("  %-42s %10.3f %10.4f\n", name, s.mean_sum_squared, s.rms);
    };
    row("previous frame", previous);
    row("AR(3), least squares", ar_score);
    row("CRBM mean-field step from previous frame", mean_field);
    row("CRBM one chain, 30 Gibbs steps", one_chain);
    char label[64];
    std::snprintf(label, sizeof label, "CRBM predictive mean (%d chains x 30 steps)", chains);
    row(label, predictive_mean);
    if (require && !(mean_field.mean_sum_squared < previous.mean_sum_squared &&
                     mean_field.mean_sum_squared < ar_score.mean_sum_squared)) {
      std::fprintf(stderr, "the CRBM's mean-field prediction does not beat both baselines\n");
      return 3;
    }
  } catch (const crbm::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
