// The trainer and the sampler on every backend: learning on synthetic multi-style data, style
// control, determinism, checkpoint/resume, CPU against OpenCL, and no host round trips.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <set>
#include <thread>

#include "crbm/conditional_dbn.hpp"
#include "crbm/conditional_rbm.hpp"
#include "crbm/error.hpp"
#include "crbm/factored_conditional_rbm.hpp"
#include "crbm/generation.hpp"
#include "crbm/instrumentation.hpp"
#include "crbm/io.hpp"
#include "crbm/registry.hpp"
#include "crbm/training.hpp"
#include "crbm/workflow.hpp"
#include "harness.hpp"
#include "synthetic.hpp"

using namespace crbm;
using crbm::test::crossing_frequency;
using crbm::test::oscillator_sequences;
using crbm::test::oscillator_styles;
using crbm::test::without_labels;

namespace {

FcrbmConfig small_fcrbm() {
  FcrbmConfig c;
  c.visible = 4;
  c.hidden = 40;
  c.order = 4;
  c.labels = 3;
  c.style_features = 6;
  c.factors = {24, 24, 24};
  // The release's 0.01 starts the three-way products at a near-saddle that tens of thousands of
  // steps on real data escape; a test this small starts further out.
  c.init_scale = 0.1f;
  return c;
}

// A CRBM for one unlabelled oscillator of 4 dimensions (oscillator_sequences(1, 200, 6)), whose
// training diverges at rates of a few hundred times the demo's.
CrbmConfig divergence_crbm() {
  CrbmConfig c;
  c.visible = 4;
  c.hidden = 20;
  return c;
}

TrainingConfig quick(int epochs, int k, std::int64_t batch = 50) {
  TrainingConfig t;
  t.epochs = epochs;
  t.cd_steps = k;
  t.batch_size = batch;
  t.momentum_delay = 2;
  t.seed = 7;
  return t;
}

// Mean squared one-step prediction error of a model and of the previous-frame baseline.
std::pair<double, double> prediction_errors(Model& m, const SequenceData& data,
                                            const SamplerConfig& sc) {
  Backend& be = m.backend();
  const auto frames = data.valid_frames(m.order());
  Tensor out = be.alloc(static_cast<std::int64_t>(frames.size()), m.visible_dim());
  predict_frames({&m}, data, frames, sc, out);
  const auto pred = be.download(out);
  const auto all = be.download(data.frames);
  const std::int64_t d = m.visible_dim();
  double model_err = 0, prev_err = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    for (std::int64_t k = 0; k < d; ++k) {
      const double truth = all[frames[i] * d + k];
      model_err += std::pow(pred[i * d + k] - truth, 2);
      prev_err += std::pow(all[(frames[i] - 1) * d + k] - truth, 2);
    }
  }
  return {model_err / frames.size(), prev_err / frames.size()};
}

// The learning checks shared by the model tests: the reconstruction error halves over training
// and a one-step mean-field prediction beats the previous frame.
void check_learned(Model& m, const SequenceData& data, const std::vector<double>& errors) {
  REQUIRE(!errors.empty());
  INFO("reconstruction error: first " << errors.front() << ", last " << errors.back());
  CHECK(errors.back() < 0.5 * errors.front());
  SamplerConfig mean_field = SamplerConfig::for_model(m.type());
  mean_field.gibbs_steps = 0;
  const auto [model_err, prev_err] = prediction_errors(m, data, mean_field);
  INFO("one-step MSE: model " << model_err << ", previous frame " << prev_err);
  CHECK(model_err < prev_err);
}

// Three streams at once, stream k conditioned on style k, each started from the history of
// another style (so only the labels can bring it to style k): each must oscillate at its own
// style's frequency.
void check_generates_styles(Model& m, const SequenceData& data) {
  Backend& be = m.backend();
  const auto& styles = oscillator_styles();
  const std::int64_t streams = 3, frames = 400, d = 4;
  Sampler sampler(m, streams, SamplerConfig::for_model(m.type()));
  const auto all = be.download(data.frames);
  std::vector<float> history;
  for (std::int64_t s = 0; s < streams; ++s) {
    const std::int64_t other = (s + 1) % streams;
    const std::int64_t start = data.starts[static_cast<std::size_t>(other * 2)] + 100;
    history.insert(history.end(), all.begin() + start * d, all.begin() + (start + m.order()) * d);
  }
  sampler.set_history(history);
  std::vector<float> schedule;
  for (std::int64_t f = 0; f < frames; ++f)
    for (std::int64_t s = 0; s < streams; ++s)
      for (std::int64_t l = 0; l < 3; ++l) schedule.push_back(l == s ? 1.0f : 0.0f);
  Tensor labels = be.alloc(frames, streams * 3), out = be.alloc(frames, streams * d);
  be.upload(labels, schedule.data(), schedule.size());
  sampler.generate(frames, labels, out);
  const auto gen = be.download(out);
  for (float v : gen) REQUIRE(std::isfinite(v));
  for (std::int64_t s = 0; s < streams; ++s) {
    const double f = crossing_frequency(gen, d, 100, frames - 100, streams, s * d);
    INFO("stream conditioned on style "
         << s << ": frequency " << f << " (styles: " << styles[0].omega << ", " << styles[1].omega
         << ", " << styles[2].omega << ")");
    std::size_t closest = 0;
    for (std::size_t k = 1; k < styles.size(); ++k) {
      if (std::fabs(f - styles[k].omega) < std::fabs(f - styles[closest].omega)) closest = k;
    }
    CHECK(closest == static_cast<std::size_t>(s));
  }
}

std::vector<std::vector<float>> snapshot(Model& m) {
  std::vector<std::vector<float>> out;
  for (auto& p : m.parameters()) out.push_back(m.backend().download(p.value));
  return out;
}

struct Trained {
  std::vector<std::vector<float>> parameters;
  EpochReport last;  // the report of the last epoch run
};

// A small FCRBM trained under `config`: from the checkpoint `resume` when given, to the end or,
// with stop_after > 0, to that epoch, and then checkpointed to `checkpoint`.
Trained train_small_fcrbm(Backend& be, const SequenceData& data, const TrainingConfig& config,
                          int stop_after, const std::string& resume,
                          const std::string& checkpoint) {
  FactoredConditionalRbm m(be, small_fcrbm());
  Trainer trainer(m, data, config);
  if (!resume.empty()) load_checkpoint(resume, trainer);
  Trained out;
  trainer.run([&](const EpochReport& r) {
    out.last = r;
    return r.epoch != stop_after;
  });
  if (stop_after > 0) save_checkpoint(checkpoint, trainer);
  out.parameters = snapshot(m);
  return out;
}

}  // namespace

TEST_CASE("a CRBM learns an oscillator and predicts better than the previous frame",
          "[training][crbm]") {
  CRBM_BACKEND_UNDER_TEST(be);
  auto seqs = oscillator_sequences(3, 300, 1);
  seqs.resize(3);  // style 0 only
  const SequenceData data = upload_sequences(be, without_labels(seqs));
  CrbmConfig c;
  c.visible = 4;
  c.hidden = 30;
  c.order = 3;
  ConditionalRbm m(be, c);
  TrainingConfig t = quick(30, 1);
  t.learning_rate_scale = 10;  // 1e-2: the demo's 1e-3 needs thousands of epochs
  Trainer trainer(m, data, t);
  std::vector<double> errors;
  trainer.run([&](const EpochReport& r) {
    errors.push_back(r.reconstruction_error);
    CHECK(std::isfinite(r.reconstruction_error));
    return true;
  });
  REQUIRE(errors.size() == 30);
  check_learned(m, data, errors);
}

TEST_CASE("an FCRBM learns three styles and generates the one it is conditioned on",
          "[training][fcrbm][slow]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const SequenceData data = upload_sequences(be, oscillator_sequences(2, 400, 2));
  FactoredConditionalRbm m(be, small_fcrbm());
  TrainingConfig t = quick(40, 3, 10);
  // The release's unit noise on the past is meant for z-scored mocap; on these small series it
  // damps the learnt dynamics to a fixed point, so the test trains without it.
  t.past_noise = 0.0f;
  t.learning_rate_scale = 10;  // few frames: the release's rates need far more steps
  std::vector<double> errors;
  Trainer(m, data, t).run([&](const EpochReport& r) {
    errors.push_back(r.reconstruction_error);
    return true;
  });
  check_learned(m, data, errors);

  check_generates_styles(m, data);
}

TEST_CASE("the comparison models train and generate: style biases, gated, factored without labels",
          "[training][models][slow]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const auto labelled = oscillator_sequences(2, 400, 2);
  for (const std::string type : {"style-crbm", "gated-crbm", "factored-crbm"}) {
    INFO(type);
    const bool styled = type != "factored-crbm";
    auto seqs = labelled;
    if (!styled) {
      seqs.resize(2);  // style 0 only
      seqs = without_labels(seqs);
    }
    const SequenceData data = upload_sequences(be, seqs);
    std::unique_ptr<Model> m;
    TrainingConfig t = quick(150, 3, 10);
    t.learning_rate_scale = 10;
    if (styled) {
      CrbmConfig c;
      c.visible = 4;
      c.hidden = 40;
      c.order = 4;
      c.labels = 3;
      c.gated = type == "gated-crbm";
      m = std::make_unique<ConditionalRbm>(be, c);
    } else {
      FcrbmConfig c = small_fcrbm();
      c.labels = 0;
      m = std::make_unique<FactoredConditionalRbm>(be, c);
      t = quick(40, 3, 10);  // as the FCRBM test trains
      t.learning_rate_scale = 10;
      t.past_noise = 0.0f;
    }
    REQUIRE(m->type() == type);
    std::vector<double> errors;
    Trainer(*m, data, t).run([&](const EpochReport& r) {
      errors.push_back(r.reconstruction_error);
      return true;
    });
    check_learned(*m, data, errors);
    // Two streams from the same history generate finite frames; for the style-aware models,
    // conditioned on styles 0 and 2, and the labels must make them differ. (How well each model
    // reproduces its style is what `crbm compare` measures.)
    Sampler sampler(*m, 2, SamplerConfig::for_model(type));
    const auto all = be.download(data.frames);
    std::vector<float> history(all.begin() + 100 * 4, all.begin() + (100 + m->order()) * 4);
    history.insert(history.end(), history.begin(), history.end());
    sampler.set_history(history);
    const std::int64_t frames = 200;
    Tensor labels = be.alloc(frames, 2 * m->label_dim()), out = be.alloc(frames, 2 * 4);
    if (styled) {
      std::vector<float> y(static_cast<std::size_t>(frames * 2 * 3), 0.0f);
      for (std::size_t f = 0; f < static_cast<std::size_t>(frames); ++f)
        y[f * 6] = y[f * 6 + 5] = 1.0f;
      be.upload(labels, y.data(), y.size());
    }
    sampler.generate(frames, labels, out);
    const auto gen = be.download(out);
    double differ = 0;
    for (std::size_t i = 0; i < gen.size(); i += 8) {
      for (std::size_t k = 0; k < 4; ++k) {
        REQUIRE(std::isfinite(gen[i + k]));
        REQUIRE(std::isfinite(gen[i + 4 + k]));
        differ += std::fabs(gen[i + k] - gen[i + 4 + k]) / double(gen.size() / 2);
      }
    }
    INFO("mean |stream 0 - stream 1| = " << differ);
    if (styled) CHECK(differ > 0.05);
  }
}

TEST_CASE("a conditional DBN trains layer by layer and generates top-down", "[training][cdbn]") {
  CRBM_BACKEND_UNDER_TEST(be);
  auto seqs = oscillator_sequences(2, 300, 3);
  seqs.resize(2);
  const SequenceData data = upload_sequences(be, without_labels(seqs));
  ConditionalDbn dbn(be, 4, {{30, 3}, {20, 2}}, 1e-2f);
  TrainingConfig t = quick(15, 1);
  std::vector<std::vector<double>> errors(2);
  train_dbn(dbn, data, t, [&](std::size_t layer, const EpochReport& r) {
    errors.at(layer).push_back(r.reconstruction_error);
    return true;
  });
  for (int l = 0; l < 2; ++l) {
    INFO("layer " << l + 1);
    REQUIRE(errors[l].size() == 15);
    CHECK(errors[l].back() < errors[l].front());
  }
  // Noise per data dimension (jitter and offset) reaches layer 1 only: layer 2, with 30
  // visibles, trains too.
  ConditionalDbn noisy(be, 4, {{30, 3}, {20, 2}}, 1e-2f);
  TrainingConfig per_dim = quick(3, 1);
  per_dim.past_noise_per_dim = {0.5f, 0.0f, 0.0f, 0.0f};
  per_dim.past_offset_noise_per_dim = {0.0f, 0.3f, 0.0f, 0.0f};
  int epochs = 0;
  REQUIRE_NOTHROW(train_dbn(noisy, data, per_dim, [&](std::size_t, const EpochReport&) {
    ++epochs;
    return true;
  }));
  CHECK(epochs == 6);
  ConditionalDbn quiet(be, 4, {{30, 3}, {20, 2}}, 1e-2f);
  train_dbn(quiet, data, quick(3, 1));
  CHECK(snapshot(noisy.layer(0)) != snapshot(quiet.layer(0)));
  const SequenceData upper = dbn.filter(0, data);
  CHECK(upper.dim() == 30);
  CHECK(upper.starts[0] == 3);
  for (float p : be.download(upper.frames)) {
    REQUIRE(p >= 0.0f);
    REQUIRE(p <= 1.0f);
  }
  Sampler sampler(dbn.layer_pointers(), 1, SamplerConfig::for_model("cdbn"));
  CHECK(sampler.history_frames() == 5);
  const auto all = be.download(data.frames);
  sampler.set_history(std::vector<float>(all.begin() + 40, all.begin() + 40 + 5 * 4));
  Tensor out = be.alloc(200, 4);
  sampler.generate(200, Tensor(), out);
  const auto gen = be.download(out);
  double peak = 0;
  for (float v : gen) {
    REQUIRE(std::isfinite(v));
    peak = std::max(peak, double(std::fabs(v)));
  }
  CHECK(peak < 5.0);  // stays in the range of the data (|x| <= ~1)
}

TEST_CASE("training is bit-identical for a seed, and resume equals the uninterrupted run",
          "[training][determinism]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const SequenceData data = upload_sequences(be, oscillator_sequences(1, 200, 4));
  const auto train = [&](int epochs, const std::string& resume_from, const std::string& save_to) {
    auto m = std::make_unique<FactoredConditionalRbm>(be, small_fcrbm());
    TrainingConfig t = quick(epochs, 2);
    Trainer trainer(*m, data, t);
    if (!resume_from.empty()) load_checkpoint(resume_from, trainer);
    trainer.run();
    if (!save_to.empty()) save_checkpoint(save_to, trainer);
    return snapshot(*m);
  };
  const auto a = train(4, "", "");
  const auto b = train(4, "", "");
  CHECK(a == b);
  char path[] = "/tmp/crbm-checkpoint-XXXXXX";
  const int fd = mkstemp(path);
  REQUIRE(fd >= 0);
  close(fd);
  train(2, "", path);
  const auto resumed = train(4, path, "");
  CHECK(resumed == a);
  {  // Resuming at half the rate halves the stored increments (momentum) as well.
    FactoredConditionalRbm m(be, small_fcrbm());
    TrainingConfig t = quick(4, 2);
    t.learning_rate_scale = 0.5f;
    Trainer trainer(m, data, t);
    load_checkpoint(path, trainer);
    const SafetensorsFile file = read_safetensors(path);
    for (const auto& p : m.parameters()) {
      INFO(p.name);
      const auto stored = file.find("increment." + p.name, path).data;
      const auto now = be.download(p.increment);
      REQUIRE(now.size() == stored.size());
      for (std::size_t i = 0; i < now.size(); i += 7) CHECK(now[i] == 0.5f * stored[i]);
    }
  }
  std::remove(path);
  const auto other_seed = [&] {
    auto m = std::make_unique<FactoredConditionalRbm>(be, small_fcrbm());
    TrainingConfig t = quick(4, 2);
    t.seed = 8;
    Trainer(*m, data, t).run();
    return snapshot(*m);
  }();
  CHECK(other_seed != a);
}

TEST_CASE("an FCRBM trains alike on its collapsed and factored chains, with the same draws",
          "[training][fcrbm]") {
  CRBM_BACKEND_UNDER_TEST(be);
  // Three styles, shuffled into every minibatch: the trainer orders each batch's rows by label
  // and the model runs each label's rows on its collapsed weights, or the factored products.
  const SequenceData data = upload_sequences(be, oscillator_sequences(2, 200, 3));
  const auto train = [&](ChainPath path, bool* collapsed) {
    FactoredConditionalRbm m(be, small_fcrbm());
    m.set_chain_path(path);
    Trainer(m, data, quick(2, 3)).run();
    *collapsed = m.collapsed_by_group();
    return snapshot(m);
  };
  bool collapsed = false, factored = true, chosen = false;
  const auto a = train(ChainPath::kCollapsed, &collapsed);
  const auto b = train(ChainPath::kFactored, &factored);
  train(ChainPath::kAuto, &chosen);
  CHECK(collapsed);
  CHECK_FALSE(factored);
  CHECK(chosen == (be.name() == "cpu"));  // the cost rule: the CPU backend only
  // Only the rounding differs (the same rows, the same draws): after 2 epochs of 16 steps the
  // parameters agree to within float rounding grown by training, far below their changes.
  double worst = 0, moved = 0;
  FactoredConditionalRbm start(be, small_fcrbm());
  const auto s0 = snapshot(start);
  for (std::size_t p = 0; p < a.size(); ++p) {
    for (std::size_t i = 0; i < a[p].size(); ++i) {
      worst = std::max(worst, double(std::fabs(a[p][i] - b[p][i])));
      moved = std::max(moved, double(std::fabs(b[p][i] - s0[p][i])));
    }
  }
  INFO("largest difference " << worst << ", largest change in training " << moved);
  CHECK(worst < 1e-6);
  CHECK(moved > 1e-2);
}

TEST_CASE("the learning-rate decay and the chain start: schedules, effects, and resume across them",
          "[training][determinism]") {
  CRBM_BACKEND_UNDER_TEST(be);
  TrainingConfig t = quick(10, 2);
  t.rate_decay_epochs = 4;
  t.final_rate_fraction = 0.2f;
  CHECK(t.rate_factor(0) == 1.0f);
  CHECK(t.rate_factor(5) == 1.0f);
  CHECK(t.rate_factor(6) == Approx(0.8));  // the first of the last 4 epochs
  CHECK(t.rate_factor(8) == Approx(0.4));
  CHECK(t.rate_factor(9) == Approx(0.2));  // the last epoch
  TrainingConfig bad = t;
  bad.rate_decay_epochs = 11;
  CHECK_THROWS_WITH(bad.validate(),
                    Catch::Contains("rate decay epochs must be in [0, epochs = 10]"));
  bad = t;
  bad.final_rate_fraction = 1.5f;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("final rate fraction"));
  // Stopped in the middle of the decay and resumed, training ends where the uninterrupted run
  // does; and the decay changes the result.
  const SequenceData data = upload_sequences(be, oscillator_sequences(1, 200, 4));
  const test::TempDir dir("decay");
  const std::string path = dir / "decay.ckpt";
  const auto train = [&](const TrainingConfig& config, int stop_after, const std::string& resume) {
    return train_small_fcrbm(be, data, config, stop_after, resume, path).parameters;
  };
  const auto whole = train(t, 0, "");
  train(t, 8, "");
  CHECK(train(t, 0, path) == whole);
  TrainingConfig constant = t;
  constant.rate_decay_epochs = 0;
  CHECK(train(constant, 0, "") != whole);
  // The negative chain from each frame's previous frame: another result, as repeatable, and
  // resumable as exactly.
  TrainingConfig previous = t;
  previous.chain_start = ChainStart::kPreviousFrame;
  const auto from_previous = train(previous, 0, "");
  CHECK(from_previous != whole);
  CHECK(train(previous, 0, "") == from_previous);
  train(previous, 7, "");
  CHECK(train(previous, 0, path) == from_previous);
  CHECK(parse_chain_start("previous-frame") == ChainStart::kPreviousFrame);
  CHECK(std::string(chain_start_name(ChainStart::kData)) == "data");
  CHECK_THROWS_WITH(parse_chain_start("noise"),
                    Catch::Contains("valid choices: data, previous-frame"));
}

TEST_CASE("past noise per dimension: all equal is the one stddev, each dimension its own",
          "[training][determinism]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const SequenceData data = upload_sequences(be, oscillator_sequences(1, 200, 4));
  const test::TempDir dir("noise");
  const std::string path = dir / "noise.ckpt";
  TrainingConfig t = quick(6, 2);
  t.past_noise = 0.4f;
  const auto train = [&](const TrainingConfig& config, int stop_after = 0,
                         const std::string& resume = "") {
    return train_small_fcrbm(be, data, config, stop_after, resume, path).parameters;
  };
  const auto one = train(t);
  TrainingConfig equal = t;
  equal.past_noise_per_dim = {0.4f, 0.4f, 0.4f, 0.4f};
  const auto per_dim = train(equal);
  REQUIRE(per_dim.size() == one.size());
  for (std::size_t p = 0; p < one.size(); ++p)
    for (std::size_t i = 0; i < one[p].size(); ++i)
      REQUIRE(per_dim[p][i] == Approx(one[p][i]).margin(1e-5));
  // Noise on the first dimension only: another result than on all or on none, as repeatable,
  // and resumed exactly (the stddevs come from the config, not the checkpoint).
  TrainingConfig first = t;
  first.past_noise_per_dim = {0.4f, 0.0f, 0.0f, 0.0f};
  TrainingConfig none = t;
  none.past_noise_per_dim = {0.0f, 0.0f, 0.0f, 0.0f};
  const auto only_first = train(first);
  CHECK(only_first != one);
  CHECK(only_first != train(none));
  CHECK(train(first) == only_first);
  train(first, 3);
  CHECK(train(first, 0, path) == only_first);
  // The past_noise scalar no longer matters once the dimensions have theirs.
  first.past_noise = 3.0f;
  CHECK(train(first) == only_first);
  TrainingConfig bad = t;
  bad.past_noise_per_dim = {0.4f, -0.1f, 0.0f, 0.0f};
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("past noise per dimension must be finite"));
  bad.past_noise_per_dim = {0.4f, 0.4f};
  FactoredConditionalRbm m(be, small_fcrbm());
  CHECK_THROWS_WITH(Trainer(m, data, bad),
                    Catch::Contains("2 past noise values per dimension for the fcrbm's 4 visible"));
}

TEST_CASE("past offset noise: one draw per row and dimension, for every past frame",
          "[training][determinism]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const SequenceData data = upload_sequences(be, oscillator_sequences(1, 200, 4));
  const test::TempDir dir("offset");
  const std::string path = dir / "offset.ckpt";
  TrainingConfig t = quick(6, 2);
  t.past_noise = 0.0f;
  const auto train_order = [&](int order, const TrainingConfig& config) {
    FcrbmConfig c = small_fcrbm();
    c.order = order;
    FactoredConditionalRbm m(be, c);
    Trainer(m, data, config).run();
    return snapshot(m);
  };
  // With one past frame an offset is that frame's noise: the same draws, scaled alike.
  TrainingConfig jitter = t, offset = t;
  jitter.past_noise_per_dim = {0.4f, 0.2f, 0.0f, 0.3f};
  offset.past_offset_noise_per_dim = {0.4f, 0.2f, 0.0f, 0.3f};
  const auto a = train_order(1, offset), b = train_order(1, jitter);
  REQUIRE(a.size() == b.size());
  jitter.past_noise_per_dim = {0.4f, 0.2f, 0.1f, 0.3f};
  offset.past_offset_noise_per_dim = {0.4f, 0.2f, 0.1f, 0.3f};
  const auto c = train_order(1, offset), d = train_order(1, jitter);
  for (std::size_t p = 0; p < c.size(); ++p)
    for (std::size_t i = 0; i < c[p].size(); ++i) REQUIRE(c[p][i] == Approx(d[p][i]).margin(1e-5));
  // (a zero leaves its dimension out of the draws, so there the draws differ)
  CHECK(a != b);
  // The map the draws go through: a row per noisy dimension, its stddev in every past frame.
  CHECK(past_offset_map({0.4f, 0.0f, 0.2f}, 2) ==
        std::vector<float>{0.4f, 0, 0, 0.4f, 0, 0,    // dimension 0 in frames 1 and 2
                           0, 0, 0.2f, 0, 0, 0.2f});  // dimension 2
  CHECK(past_offset_map({0.0f, 0.0f}, 3).empty());
  CHECK(past_offset_map({0.3f}, 0).empty());
  // With four past frames one offset for all of them is another noise than one per frame.
  offset.past_offset_noise_per_dim = {0.4f, 0.0f, 0.0f, 0.0f};
  jitter.past_noise_per_dim = {0.4f, 0.0f, 0.0f, 0.0f};
  const auto shared = train_order(4, offset);
  CHECK(shared != train_order(4, jitter));
  CHECK(shared != train_order(4, t));
  CHECK(train_order(4, offset) == shared);
  // All zeros is no offset noise, bit for bit (no draws).
  TrainingConfig zeros = t;
  zeros.past_offset_noise_per_dim = {0.0f, 0.0f, 0.0f, 0.0f};
  CHECK(train_order(4, zeros) == train_order(4, t));
  // Beside the jitter, and resumed exactly (the stddevs come from the config).
  TrainingConfig both = t;
  both.past_noise = 0.4f;
  both.past_offset_noise_per_dim = {0.3f, 0.0f, 0.3f, 0.0f};
  const auto whole = train_small_fcrbm(be, data, both, 0, "", path).parameters;
  train_small_fcrbm(be, data, both, 3, "", path);
  CHECK(train_small_fcrbm(be, data, both, 0, path, path).parameters == whole);
  TrainingConfig bad = t;
  bad.past_offset_noise_per_dim = {0.4f, -0.1f, 0.0f, 0.0f};
  CHECK_THROWS_WITH(bad.validate(),
                    Catch::Contains("past offset noise per dimension must be finite"));
  bad.past_offset_noise_per_dim = {0.4f, std::nanf(""), 0.0f, 0.0f};
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("past offset noise"));
  bad.past_offset_noise_per_dim = {0.4f, 0.4f};
  FactoredConditionalRbm m(be, small_fcrbm());
  CHECK_THROWS_WITH(Trainer(m, data, bad),
                    Catch::Contains("2 past offset noise values per dimension for the fcrbm's 4"));
}

TEST_CASE("extra rows: true pasts shifted on some dimensions, trained after the regular rows",
          "[training][determinism]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const SequenceData data = upload_sequences(be, oscillator_sequences(1, 200, 4));  // 3 styles
  const test::TempDir dir("extra");
  const std::string path = dir / "extra.ckpt";
  TrainingConfig t = quick(4, 2);
  t.past_noise = 0.3f;
  std::vector<std::int32_t> frames;  // every seventh frame that has a history, from each style
  const auto valid = data.valid_frames(small_fcrbm().order);
  for (std::size_t i = 0; i < valid.size(); i += 7) frames.push_back(valid[i]);
  const std::size_t n = frames.size();
  std::vector<float> zeros(n * 2, 0.0f), up(n * 2), down(n * 2);
  for (std::size_t i = 0; i < up.size(); ++i) {
    up[i] = i % 2 ? 0.5f : -0.25f * static_cast<float>(i % 5);
    down[i] = -up[i];
  }
  // A small FCRBM trained for t's epochs, with the extra rows set before the first when `set`.
  const auto train = [&](bool set, const std::vector<int>& dims, const std::vector<float>& offsets,
                         EpochReport* last = nullptr) {
    FactoredConditionalRbm m(be, small_fcrbm());
    Trainer trainer(m, data, t);
    if (set) trainer.set_extra_rows(frames, dims, offsets);
    const EpochReport r = trainer.run();
    if (last) *last = r;
    return snapshot(m);
  };
  EpochReport plain, extra;
  const auto none = train(false, {}, {}, &plain);
  const auto unshifted = train(true, {}, {}, &extra);
  CHECK(plain.extra_rows == 0);
  CHECK(extra.extra_rows == static_cast<std::int64_t>(n));
  CHECK(extra.frames == plain.frames);
  CHECK(extra.batches == plain.batches + static_cast<std::int64_t>((n + 49) / 50));
  CHECK(unshifted != none);
  // A zero shift is no shift, bit for bit; a shift changes what is learnt, and its sign too.
  CHECK(train(true, {1, 3}, zeros) == unshifted);
  const auto shifted = train(true, {1, 3}, up);
  CHECK(shifted != unshifted);
  CHECK(shifted != train(true, {1, 3}, down));
  CHECK(train(true, {1, 3}, up) == shifted);
  // The rows are part of the training state: a checkpoint after epoch 2, resumed, trains on as
  // the uninterrupted run did.
  {
    FactoredConditionalRbm m(be, small_fcrbm());
    Trainer trainer(m, data, t);
    trainer.set_extra_rows(frames, {1, 3}, up);
    trainer.train_epoch();
    trainer.train_epoch();
    save_checkpoint(path, trainer);
    const TrainingState state = get_training_state(read_safetensors(path), path);
    CHECK(state.extra_frames.size() == n);
    CHECK(state.extra_dims == std::vector<int>{1, 3});
    CHECK(state.extra_offsets.size() == n * 2);
  }
  {
    FactoredConditionalRbm m(be, small_fcrbm());
    Trainer trainer(m, data, t);
    load_checkpoint(path, trainer);
    CHECK(trainer.extra_frames().size() == n);
    trainer.run();
    CHECK(snapshot(m) == shifted);
  }
  // A damaged checkpoint is refused with what is wrong.
  SafetensorsFile file = read_safetensors(path);
  for (auto& tensor : file.tensors)
    if (tensor.name == "extra.frames") tensor.data[0] = 1.5f;
  CHECK_THROWS_WITH(get_training_state(file, "ckpt"), Catch::Contains("not a frame number"));
  file = read_safetensors(path);
  file.metadata.erase("crbm.training.extra_dims");
  CHECK_THROWS_WITH(get_training_state(file, "ckpt"), Catch::Contains("do not fit"));
  // Bad rows are refused before anything changes: the rows set before stay.
  FactoredConditionalRbm m(be, small_fcrbm());
  Trainer trainer(m, data, t);
  trainer.set_extra_rows(frames, {1, 3}, up);
  CHECK_THROWS_WITH(trainer.set_extra_rows({0}, {}, {}),
                    Catch::Contains("frame 0 has no 4-frame history inside its sequence"));
  CHECK_THROWS_WITH(trainer.set_extra_rows({200}, {}, {}), Catch::Contains("frame 200 has no"));
  CHECK_THROWS_WITH(trainer.set_extra_rows(frames, {3, 1}, up),
                    Catch::Contains("dimension 1 is out of range or order"));
  CHECK_THROWS_WITH(trainer.set_extra_rows(frames, {1, 4}, up),
                    Catch::Contains("dimension 4 is out of range or order"));
  CHECK_THROWS_WITH(trainer.set_extra_rows(frames, {1}, up), Catch::Contains("offsets for"));
  std::vector<float> bad = up;
  bad[3] = std::nanf("");
  CHECK_THROWS_WITH(trainer.set_extra_rows(frames, {1, 3}, bad), Catch::Contains("not finite"));
  CHECK(trainer.extra_frames().size() == n);
  trainer.run();
  CHECK(snapshot(m) == shifted);
  // An empty list removes them: training on is as without them.
  FactoredConditionalRbm again(be, small_fcrbm());
  Trainer cleared(again, data, t);
  cleared.set_extra_rows(frames, {1, 3}, up);
  cleared.set_extra_rows({}, {}, {});
  cleared.run();
  CHECK(snapshot(again) == none);
}

TEST_CASE("rollout offsets: the model's own rollouts against the true frames, on some dimensions",
          "[training][generation]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const auto seqs = without_labels(oscillator_sequences(1, 60, 2));
  const SequenceData data = upload_sequences(be, seqs);
  CrbmConfig c;
  c.visible = 4;
  c.hidden = 10;
  c.order = 3;
  ConditionalRbm m(be, c);
  // Every weight 0: each generated frame is the visible bias a, whatever the history.
  const std::vector<float> bias = {0.5f, -1.0f, 2.0f, 0.25f};
  for (auto& p : m.parameters()) {
    be.fill(p.value, 0.0f);
    if (p.name == "a") be.upload(p.value, bias.data(), bias.size());
  }
  const std::vector<int> dims = {0, 2};
  const int length = 5;
  const float clip = 1.5f;
  const RolloutOffsets r = rollout_offsets(m, data, dims, length, 40, SamplerConfig(), clip, 9);
  REQUIRE(r.frames.size() == 40);
  REQUIRE(r.offsets.size() == 80);
  std::set<std::int32_t> distinct;
  for (std::size_t i = 0; i < r.frames.size(); ++i) {
    const std::int32_t f = r.frames[i];
    distinct.insert(f);
    // Inside one sequence of 60 frames, with the history and the rollout before it.
    const std::int32_t q = f / 60, at = f % 60;
    REQUIRE(q < 3);
    CHECK(at >= c.order + length);
    for (std::size_t j = 0; j < dims.size(); ++j) {
      double mean = 0;
      for (int k = 1; k <= c.order; ++k) {
        const auto row = static_cast<std::size_t>(at - k);
        mean +=
            bias[static_cast<std::size_t>(dims[j])] -
            seqs[static_cast<std::size_t>(q)].frames[row * 4 + static_cast<std::size_t>(dims[j])];
      }
      mean /= c.order;
      const double expected = std::max(-double(clip), std::min(double(clip), mean));
      CHECK(r.offsets[i * 2 + j] == Approx(expected).margin(1e-5));
    }
  }
  CHECK(distinct.size() > 20);
  // One seed, one draw; another seed, other starts.
  CHECK(rollout_offsets(m, data, dims, length, 40, SamplerConfig(), clip, 9).frames == r.frames);
  CHECK(rollout_offsets(m, data, dims, length, 40, SamplerConfig(), clip, 10).frames != r.frames);
  CHECK_THROWS_WITH(rollout_offsets(m, data, dims, 57, 4, SamplerConfig(), clip, 1),
                    Catch::Contains("no sequence has room"));
  CHECK_THROWS_WITH(rollout_offsets(m, data, {2, 0}, 5, 4, SamplerConfig(), clip, 1),
                    Catch::Contains("out of range or order"));
  CHECK_THROWS_WITH(rollout_offsets(m, data, dims, 0, 4, SamplerConfig(), clip, 1),
                    Catch::Contains("at least 1 frame"));
  CHECK_THROWS_WITH(rollout_offsets(m, data, dims, 5, 4, SamplerConfig(), 0.0f, 1),
                    Catch::Contains("clip must be positive"));
}

TEST_CASE("parameter averaging: the mean of every step's parameters, and resume inside it",
          "[training][determinism]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const SequenceData data = upload_sequences(be, oscillator_sequences(1, 200, 4));
  // One step per epoch (a batch larger than the data), so each epoch's parameters are a step's.
  TrainingConfig plain = quick(6, 2, 1000);
  TrainingConfig averaged = plain;
  averaged.average_epochs = 3;
  CHECK(averaged.average_start() == 3);
  TrainingConfig bad = averaged;
  bad.average_epochs = 7;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("average epochs must be in [0, epochs = 6]"));
  // Without averaging: the parameters after steps 4, 5 and 6, and their mean in double.
  std::vector<std::vector<double>> mean;
  std::vector<std::vector<float>> last;
  {
    FactoredConditionalRbm m(be, small_fcrbm());
    Trainer trainer(m, data, plain);
    trainer.run([&](const EpochReport& r) {
      CHECK(r.averaged_steps == 0);
      if (r.epoch <= 3) return true;
      last = snapshot(m);
      if (mean.empty()) mean.assign(last.size(), {});
      for (std::size_t p = 0; p < last.size(); ++p) {
        mean[p].resize(last[p].size(), 0.0);
        for (std::size_t i = 0; i < last[p].size(); ++i) mean[p][i] += last[p][i] / 3.0;
      }
      return true;
    });
  }
  const test::TempDir dir("average");
  const std::string path = dir / "average.ckpt";
  const auto train = [&](const TrainingConfig& config, int stop_after, const std::string& resume) {
    const Trained t = train_small_fcrbm(be, data, config, stop_after, resume, path);
    if (stop_after == 0) CHECK(t.last.averaged_steps == (config.average_epochs > 0 ? 3 : 0));
    return t.parameters;
  };
  const auto whole = train(averaged, 0, "");
  double worst = 0, from_last = 0;
  for (std::size_t p = 0; p < whole.size(); ++p) {
    for (std::size_t i = 0; i < whole[p].size(); ++i) {
      worst = std::max(worst, std::fabs(whole[p][i] - mean[p][i]) / (1.0 + std::fabs(mean[p][i])));
      from_last = std::max(from_last, std::fabs(double(last[p][i]) - mean[p][i]));
    }
  }
  INFO("largest difference from the double mean " << worst << ", the mean from the last step "
                                                  << from_last);
  CHECK(worst < 1e-6);
  CHECK(from_last > 1e-3);  // the mean is not the last step's parameters
  // Stopped inside the window and resumed: exactly the uninterrupted run (the running mean and
  // its count are in the checkpoint).
  train(averaged, 5, "");
  {
    const SafetensorsFile file = read_safetensors(path);
    CHECK(file.metadata.at("crbm.training.averaged_steps") == "2");
    CHECK(file.metadata.at("crbm.training.average_start") == "3");
  }
  CHECK(train(averaged, 0, path) == whole);
  // A checkpoint from before the window resumes into averaging; one from inside it without the
  // running mean is refused, with what to do.
  train(plain, 2, "");
  CHECK(train(averaged, 0, path) == whole);
  train(plain, 5, "");
  CHECK_THROWS_WITH(train(averaged, 0, path), Catch::Contains("holds no running mean") &&
                                                  Catch::Contains("at or before epoch 3"));
}

TEST_CASE("a CD step and a generated frame make no host round trip and no allocation",
          "[training][counters]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const SequenceData data = upload_sequences(be, oscillator_sequences(1, 500, 5));
  FactoredConditionalRbm m(be, small_fcrbm());
  TrainingConfig t = quick(2, 10);
  Trainer trainer(m, data, t);
  trainer.train_epoch();  // warm up
  reset_counters(be);
  const EpochReport r = trainer.train_epoch();
  INFO("an epoch of " << r.batches << " CD-10 steps: " << counters(be).launches << " launches");
  CHECK(r.batches >= 5);
  // Per epoch: one upload (the minibatch order) and one download + wait (the error scalar),
  // however many steps.
  CHECK(counters(be).uploads == 1);
  CHECK(counters(be).downloads == 1);
  CHECK(counters(be).waits == 1);
  CHECK(counters(be).allocations == 0);

  Sampler sampler(m, 4, SamplerConfig::for_model("fcrbm"));
  sampler.set_history(std::vector<float>(static_cast<std::size_t>(4 * m.order() * 4), 0.1f));
  Tensor labels = be.alloc(4, 3), frame = be.alloc(4, 4);
  be.fill(labels, 1.0f / 3);
  sampler.step(labels, frame);
  reset_counters(be);
  for (int i = 0; i < 5; ++i) sampler.step(labels, frame);
  CHECK(counters(be).uploads == 0);
  CHECK(counters(be).downloads == 0);
  CHECK(counters(be).waits == 0);
  CHECK(counters(be).allocations == 0);
}

TEST_CASE("training diverging to NaN stops with a clear message", "[training][errors]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const SequenceData data = upload_sequences(be, without_labels(oscillator_sequences(1, 200, 6)));
  ConditionalRbm m(be, divergence_crbm());
  TrainingConfig t = quick(20, 1);
  t.learning_rate_scale = 1e6f;
  Trainer trainer(m, data, t);
  CHECK_THROWS_AS(trainer.run(), TrainingDiverged);
  Trainer again(m, data, t);
  CHECK_THROWS_WITH(again.run(),
                    Catch::Contains("diverged in epoch 1") && Catch::Contains("parameter norm"));
}

TEST_CASE("a diverged epoch goes back to the epoch before at half the rate, as a resumed run would",
          "[training][errors][determinism]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const SequenceData data = upload_sequences(be, without_labels(oscillator_sequences(1, 200, 6)));
  const CrbmConfig c = divergence_crbm();
  // At this rate an early epoch diverges (here epoch 3), with momentum from epoch 2 on, so that
  // the increments kept at an epoch's start matter.
  TrainingConfig t = quick(6, 1);
  t.momentum_delay = 1;
  t.learning_rate_scale = 1000;
  // No averaging; averaging from epoch 3; from epoch 1 (going back then restores a running mean).
  const int averaging = GENERATE(0, 4, 6);
  INFO("average_epochs " << averaging);
  t.average_epochs = averaging;
  // The halved rate for the rest of the run, or for 2 epochs and then the rate before it.
  const int halved_for = GENERATE(0, 2);
  INFO("halved_rate_epochs " << halved_for);
  t.halved_rate_epochs = halved_for;
  if (halved_for > 0) t.divergence_retries = 6;  // at 1000x, a return to the rate may diverge again
  std::vector<EpochReport> reports;
  std::vector<int> halved_at;
  std::vector<std::vector<float>> guarded;
  {
    ConditionalRbm m(be, c);
    Trainer trainer(m, data, t);
    trainer.run([&](const EpochReport& r) {
      reports.push_back(r);
      return true;
    });
    REQUIRE(reports.size() == 6);
    halved_at = trainer.rate_halved_at();
    REQUIRE(!halved_at.empty());  // the case needs a divergence
    CHECK(trainer.state().rate_halved_at == halved_at);
    int halvings = 0;
    bool returned = false;  // an epoch ran at a higher rate than the one before
    for (const auto& r : reports) {
      CHECK(std::isfinite(r.parameter_norm));
      // Each halving is recorded at the epoch the lower rate runs from: the one before the
      // diverged epoch (its start is kept), or the first.
      for (int i = halvings; i < halvings + r.repeats; ++i)
        CHECK(halved_at[static_cast<std::size_t>(i)] == std::max(1, r.epoch - 1));
      halvings += r.repeats;
      CHECK(r.rate_halvings == halvings);
      // The epoch's rate: the halvings so far from epochs up to it that have not run out.
      const auto in_effect = std::count_if(
          halved_at.begin(), halved_at.begin() + halvings,
          [&](int h) { return h <= r.epoch && (halved_for == 0 || r.epoch < h + halved_for); });
      CHECK(r.rate_fraction == std::ldexp(1.0, -static_cast<int>(in_effect)));
      const int until = r.repeated_from + halved_for - 1;
      CHECK(r.halved_until == (r.repeats > 0 && halved_for > 0 && until < 6 ? until : 0));
      if (&r != &reports.front() && r.rate_fraction > (&r - 1)->rate_fraction) returned = true;
    }
    CHECK(halvings == static_cast<int>(halved_at.size()));
    CHECK(halvings <= t.divergence_retries);
    CHECK(returned == (halved_for > 0));  // a halving for 2 epochs runs out within the 6
    guarded = snapshot(m);
  }
  // The same run by hand: each epoch by a trainer of its own at the rate that epoch finally ran
  // at, continuing the state of the one before (restore rescales the increments), none allowed
  // to repeat. Going back to anything but the kept start, or at another rate, differs.
  ConditionalRbm by_hand(be, c);
  TrainingState state;
  for (int e = 1; e <= 6; ++e) {
    TrainingConfig stage = t;
    stage.divergence_retries = 0;
    stage.learning_rate_scale = std::ldexp(t.learning_rate_scale, -t.halvings_in(e - 1, halved_at));
    Trainer trainer(by_hand, data, stage);
    if (e > 1) trainer.restore(state);
    trainer.train_epoch();
    state = trainer.state();
  }
  CHECK(snapshot(by_hand) == guarded);
  // Without repeats the first divergence throws.
  const auto first = std::find_if(reports.begin(), reports.end(),
                                  [](const EpochReport& r) { return r.repeats > 0; });
  ConditionalRbm m(be, c);
  TrainingConfig once = t;
  once.divergence_retries = 0;
  Trainer trainer(m, data, once);
  for (int e = 1; e < first->epoch; ++e) trainer.train_epoch();
  CHECK_THROWS_WITH(trainer.train_epoch(),
                    Catch::Contains("diverged in epoch " + std::to_string(first->epoch) + ": "));
}

TEST_CASE("the repeats after a divergence have a limit, and checkpoints keep what they go back to",
          "[training][errors]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const SequenceData data = upload_sequences(be, without_labels(oscillator_sequences(1, 200, 6)));
  const CrbmConfig c = divergence_crbm();
  TrainingConfig t = quick(6, 1);
  {
    t.learning_rate_scale = 1e6f;  // diverges at a quarter of it as well
    t.divergence_retries = 2;
    ConditionalRbm m(be, c);
    Trainer trainer(m, data, t);
    CHECK_THROWS_WITH(trainer.run(),
                      Catch::Contains("diverged in epoch 1 at 0.25 of the learning rate set, which "
                                      "had been halved 2 times after divergences (from epochs 1, "
                                      "1), the limit of 2 divergence retries: "));
    t.divergence_retries = -1;
    CHECK_THROWS_WITH(Trainer(m, data, t), Catch::Contains("divergence retries must be >= 0"));
    t.divergence_retries = 2;
    t.halved_rate_epochs = -1;
    CHECK_THROWS_WITH(Trainer(m, data, t),
                      Catch::Contains("halved-rate epochs must be >= 0 (0: the rest of the run)"));
    t.halved_rate_epochs = 0;
  }
  {  // A run that never diverges is the same, bit for bit, with repeats allowed or not, and
     // whether a halving would last or end.
    TrainingConfig calm = quick(4, 1);
    calm.average_epochs = 2;
    ConditionalRbm a(be, c), b(be, c), d(be, c);
    calm.divergence_retries = 0;
    Trainer(a, data, calm).run();
    calm.divergence_retries = 3;
    Trainer(b, data, calm).run();
    calm.halved_rate_epochs = 1;
    Trainer(d, data, calm).run();
    CHECK(snapshot(a) == snapshot(b));
    CHECK(snapshot(a) == snapshot(d));
  }
  t.divergence_retries = 3;
  t.momentum_delay = 1;
  t.learning_rate_scale = 1000;  // an epoch repeats (the case above)
  t.average_epochs = 5;
  // Resumed inside a halving that runs out, or after it, the rate returns as in the whole run.
  t.halved_rate_epochs = GENERATE(0, 2);
  INFO("halved_rate_epochs " << t.halved_rate_epochs);
  if (t.halved_rate_epochs > 0) t.divergence_retries = 6;  // a return to the rate may diverge
  ConditionalRbm whole(be, c);
  Trainer whole_run(whole, data, t);
  std::vector<int> diverged;  // the epochs whose call went back
  whole_run.run([&](const EpochReport& r) {
    if (r.repeats > 0) diverged.push_back(r.epoch);
    return true;
  });
  REQUIRE(!diverged.empty());
  // Checkpoints just before the first divergence (it goes back to the start the checkpoint
  // carries) and at the last: resumed, each gives the uninterrupted run.
  for (const int at : {diverged.front() - 1, diverged.back()}) {
    if (at < 1) continue;
    INFO("checkpoint at epoch " << at);
    char path[] = "/tmp/crbm-halved-XXXXXX";
    const int fd = mkstemp(path);
    REQUIRE(fd >= 0);
    close(fd);
    std::vector<int> kept;
    {
      ConditionalRbm m(be, c);
      Trainer trainer(m, data, t);
      for (int e = 0; e < at; ++e) trainer.train_epoch();
      kept = trainer.rate_halved_at();
      save_checkpoint(path, trainer);
    }
    const SafetensorsFile file = read_safetensors(path);
    CHECK(get_training_state(file, path).rate_halved_at == kept);
    CHECK(get_training_state(file, path).previous_values.size() == whole.parameters().size());
    if (!kept.empty()) {
      std::string list;
      for (int e : kept) list += (list.empty() ? "" : ",") + std::to_string(e);
      CHECK(file.metadata.at("crbm.training.rate_halved_at") == list);
    }
    // The halvings' span is recorded; with halvings, resuming with another span is refused
    // (the rate of the epochs run would change), and without any, every span resumes.
    CHECK(get_training_state(file, path).halved_rate_epochs == t.halved_rate_epochs);
    CHECK(file.metadata.count("crbm.training.halved_rate_epochs") ==
          (t.halved_rate_epochs > 0 ? 1u : 0u));
    {
      TrainingConfig other = t;
      other.halved_rate_epochs = t.halved_rate_epochs == 0 ? 3 : 0;
      ConditionalRbm m(be, c);
      Trainer trainer(m, data, other);
      if (kept.empty()) {
        CHECK_NOTHROW(load_checkpoint(path, trainer));
        CHECK(trainer.epoch() == at);
      } else {
        CHECK_THROWS_WITH(load_checkpoint(path, trainer),
                          Catch::Contains("resume with halved-rate epochs " +
                                          std::to_string(t.halved_rate_epochs) + " (this run has " +
                                          std::to_string(other.halved_rate_epochs) + ")"));
        CHECK(trainer.epoch() == 0);  // the trainer left at its start
      }
      SafetensorsFile f = file;
      f.metadata["crbm.training.halved_rate_epochs"] = "-1";
      CHECK_THROWS_WITH(get_training_state(f, "ckpt"),
                        Catch::Contains("crbm.training.halved_rate_epochs must be 0 or more"));
    }
    ConditionalRbm resumed(be, c);
    Trainer trainer(resumed, data, t);
    load_checkpoint(path, trainer);
    CHECK(trainer.rate_halved_at() == kept);
    trainer.run();
    CHECK(trainer.rate_halved_at() == whole_run.rate_halved_at());
    CHECK(snapshot(resumed) == snapshot(whole));
    if (!kept.empty()) {  // Malformed lists are refused with the key named.
      std::vector<std::string> malformed = {"", "1,", "x", "0", std::to_string(at + 1)};
      if (at >= 2) malformed.push_back(std::to_string(at) + ",1");  // out of order
      for (const std::string& bad : malformed) {
        SafetensorsFile f = file;
        f.metadata["crbm.training.rate_halved_at"] = bad;
        INFO("'" << bad << "'");
        CHECK_THROWS_WITH(get_training_state(f, "ckpt"),
                          Catch::Contains("crbm.training.rate_halved_at"));
      }
    }
    std::remove(path);
  }
}

TEST_CASE("CPU and OpenCL agree after a few CD steps from the same seed", "[cross]") {
  Backend* cpu = test::named_backend_or_skip("cpu");
  Backend* ocl = test::named_backend_or_skip("opencl");
  if (!cpu || !ocl) return;
  std::vector<std::vector<float>> params[2];
  Backend* bes[2] = {cpu, ocl};
  for (int b = 0; b < 2; ++b) {
    const SequenceData data = upload_sequences(*bes[b], oscillator_sequences(1, 300, 9));
    FactoredConditionalRbm m(*bes[b], small_fcrbm());
    Trainer(m, data, quick(2, 3)).run();
    params[b] = snapshot(m);
  }
  // Same random bits; the GEMMs sum in different orders (~1e-7 relative), and a Bernoulli
  // sample may flip where u lies within that of p: the parameters stay within 1e-4.
  for (std::size_t p = 0; p < params[0].size(); ++p) {
    double worst = 0;
    for (std::size_t i = 0; i < params[0][p].size(); ++i) {
      worst = std::max(worst, double(std::fabs(params[0][p][i] - params[1][p][i])));
    }
    INFO("parameter " << p << ": worst difference " << worst);
    CHECK(worst < 1e-4);
  }
}

TEST_CASE("two threads generate with separate backends and models at once", "[training][threads]") {
  if (!test::backend_or_skip()) return;
  // One backend (with its model and sampler) per thread: the documented rule.
  const auto generate = [](std::uint64_t seed, std::vector<float>* out) {
    auto be = create_backend(test::backend_name(), BackendOptions::from_env());
    FcrbmConfig config = small_fcrbm();
    config.seed = seed;  // two different models
    FactoredConditionalRbm m(*be, config);
    Sampler sampler(m, 2, SamplerConfig::for_model("fcrbm"));
    sampler.set_history(std::vector<float>(static_cast<std::size_t>(2 * m.order() * 4), 0.2f));
    Tensor labels = be->alloc(30, 2 * 3), frames = be->alloc(30, 2 * 4);
    be->fill(labels, 1.0f / 3);
    sampler.generate(30, labels, frames);
    *out = be->download(frames);
  };
  std::vector<float> alone_a, alone_b, a, b;
  generate(1, &alone_a);
  generate(2, &alone_b);
  std::thread ta(generate, 1, &a), tb(generate, 2, &b);
  ta.join();
  tb.join();
  CHECK(a == alone_a);
  CHECK(b == alone_b);
  for (float v : a) REQUIRE(std::isfinite(v));
}

TEST_CASE("training settings by name: each lands in its field, bad values name the setting",
          "[training][settings]") {
  TrainingRunOptions o = TrainingRunOptions::for_model("fcrbm");
  DataSource d;
  const std::vector<std::pair<std::string, std::string>> given = {{"epochs", "7"},
                                                                  {"batch_size", "64"},
                                                                  {"cd_steps", "3"},
                                                                  {"past_noise", "0.45"},
                                                                  {"average_epochs", "2"},
                                                                  {"seed", "18446744073"},
                                                                  {"chain_start", "previous-frame"},
                                                                  {"balance", "false"},
                                                                  {"blend_takes", "1"},
                                                                  {"ar_init", "least-squares"},
                                                                  {"root_past_noise", "0.6"},
                                                                  {"rollout_levels", "120"},
                                                                  {"rollout_fraction", "0.1"},
                                                                  {"early_stop", "yes"},
                                                                  {"feature_scale", "kinematic"},
                                                                  {"root_velocity", "foot"},
                                                                  {"root_children", "heading"},
                                                                  {"smooth_data", "0.033"},
                                                                  {"label_pattern", "_(\\w+)_"},
                                                                  {"variable", "test_data"},
                                                                  {"hidden", "600"}};
  for (const auto& [name, value] : given) set_training_setting(o, name, value, &d);
  CHECK(o.config.epochs == 7);
  CHECK(o.config.batch_size == 64);
  CHECK(o.config.cd_steps == 3);
  CHECK(o.config.past_noise == 0.45f);
  CHECK(o.config.average_epochs == 2);
  CHECK(o.config.seed == 18446744073ULL);
  CHECK(o.config.chain_start == ChainStart::kPreviousFrame);
  CHECK_FALSE(o.balance);
  CHECK(o.blend_takes);
  CHECK(o.ar_init_least_squares);
  REQUIRE(o.root_past_noise);
  CHECK(*o.root_past_noise == 0.6f);
  CHECK(o.rollout_levels.frames == 120);
  CHECK(o.rollout_levels.fraction == 0.1);
  CHECK(o.early_stop);
  CHECK(d.feature_scale == FeatureScale::kKinematic);
  CHECK(d.root_velocity == RootVelocity::kFoot);
  CHECK(d.children_in_heading_frame);
  CHECK(d.smooth_seconds == 0.033);
  CHECK(d.pattern == "_(\\w+)_");
  CHECK(d.variable == "test_data");
  CHECK(o.hyperparameters.at("hidden") == "600");  // not a setting: a hyperparameter
  // Every name the list gives is known, sorted, and the data's are left out on request.
  const std::vector<std::string> all = training_setting_names(),
                                 run = training_setting_names(false);
  CHECK(std::is_sorted(all.begin(), all.end()));
  CHECK(all.size() == run.size() + 8);
  CHECK(std::find(run.begin(), run.end(), "feature_scale") == run.end());
  CHECK(std::find(all.begin(), all.end(), "feature_scale") != all.end());

  const auto refused = [&](const std::string& name, const std::string& value, DataSource* src,
                           const std::string& message) {
    TrainingRunOptions fresh = TrainingRunOptions::for_model("fcrbm");
    CHECK_THROWS_WITH(set_training_setting(fresh, name, value, src),
                      Catch::Matchers::Contains(message));
  };
  refused("epochs", "2x", &d, "training setting 'epochs': '2x' is not an integer");
  refused("epochs", "", &d, "'' is not an integer");
  refused("epochs", "99999999999", &d, "is not an integer of 32 bits");
  refused("past_noise", "nan", &d, "'nan' is not a finite number");
  refused("past_noise", "0.4.5", &d, "is not a finite number");
  refused("seed", "-1", &d, "is not a seed");
  refused("seed", "18446744073709551616", &d, "is not a seed");
  refused("seed", " -5", &d, "is not a seed");
  {
    TrainingRunOptions big = TrainingRunOptions::for_model("fcrbm");
    set_training_setting(big, "seed", "18446744073709551615");
    CHECK(big.config.seed == 18446744073709551615ULL);
  }
  refused("balance", "maybe", &d, "is not a bool");
  refused("blend_takes", "2", &d, "is not a bool");
  refused("ar_init", "zeros", &d, "is not random or least-squares");
  refused("chain_start", "middle", &d, "middle");
  refused("feature_scale", "metric", &d, "metric");
  refused("root_children", "world", &d, "is not local or heading");
  refused("feature_scale", "kinematic", nullptr, "is a data setting");
  refused("", "1", &d, "needs a name");

  // The data's settings alone (Python's load_data): the same names and checks, and nothing else.
  DataSource alone;
  set_data_setting(alone, "label_pattern", "(\\w+)_");
  set_data_setting(alone, "smooth_data", "0.05");
  set_data_setting(alone, "labels_csv", "l.csv");
  CHECK(alone.pattern == "(\\w+)_");
  CHECK(alone.smooth_seconds == 0.05);
  CHECK(alone.labels_csv == "l.csv");
  CHECK_THROWS_WITH(
      set_data_setting(alone, "fps", "fast"),
      Catch::Matchers::Contains("training setting 'fps': 'fast' is not a finite number"));
  CHECK_THROWS_WITH(set_data_setting(alone, "epochs", "3"),
                    Catch::Matchers::Contains("'epochs' is not a data setting; they are: ") &&
                        Catch::Matchers::Contains("label_pattern") &&
                        Catch::Matchers::Contains("smooth_data"));
}
