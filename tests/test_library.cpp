// What the front ends share, tested once for every backend: the model factory, label schedules
// and the Generator (its streaming step() and generate() agree), MotionStream (frame by frame as
// the whole clip), the training state, and the prediction report.
#include <algorithm>
#include <cmath>

#include "crbm/conditional_rbm.hpp"
#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"
#include "crbm/factored_conditional_rbm.hpp"
#include "crbm/generation.hpp"
#include "crbm/io.hpp"
#include "crbm/model_factory.hpp"
#include "crbm/model_file.hpp"
#include "crbm/motion/kinematics.hpp"
#include "crbm/motion/motion_stream.hpp"
#include "crbm/motion/synthetic_gait.hpp"
#include "crbm/training.hpp"
#include "harness.hpp"
#include "synthetic.hpp"

using namespace crbm;

namespace {

Hyperparameters small_fcrbm(std::int64_t labels) {
  return {{"visible", "4"},        {"hidden", "30"},
          {"order", "3"},          {"labels", std::to_string(labels)},
          {"style_features", "5"}, {"factors", "12"},
          {"init_scale", "0.1"},   {"seed", "7"}};
}

}  // namespace

TEST_CASE("make_model makes every type from its name and hyperparameters, with the type's defaults",
          "[library][factory]") {
  CRBM_BACKEND_UNDER_TEST(be);
  for (const std::string& type : model_types()) {
    INFO(type);
    Hyperparameters h = {{"visible", "6"}};
    if (model_type_takes_labels(type)) h["labels"] = "3";
    ModelStack m = make_model(be, type, h);
    CHECK(m.type == type);
    CHECK(m.frame_dim() == 6);
    CHECK(m.label_dim() == (model_type_takes_labels(type) ? 3 : 0));
    if (type == "cdbn") {
      REQUIRE(m.dbn);
      CHECK(m.layers().size() == 2);
      CHECK(m.history_frames() == 6);  // two layers of the demo's order 3
    } else {
      REQUIRE(m.model);
      CHECK(m.model->type() == type);
      CHECK(m.history_frames() == (type == "fcrbm" || type == "factored-crbm" ? 12 : 3));
    }
  }
  // What a model reports, the factory makes again (a model file's round trip).
  ModelStack a = make_model(be, "fcrbm", small_fcrbm(2));
  ModelStack b = make_model(be, "fcrbm", a.model->hyperparameters(), HyperparameterSet::kComplete);
  CHECK(b.model->hyperparameters() == a.model->hyperparameters());
  CHECK(be.download(b.model->parameters().front().value) ==
        be.download(a.model->parameters().front().value));
  ModelStack d = make_model(
      be, "cdbn", {{"visible", "5"}, {"layer1.hidden", "8"}, {"layer2.order", "2"}, {"seed", "3"}});
  CHECK(d.dbn->layer(0).hidden_dim() == 8);
  CHECK(d.dbn->layer(1).order() == 2);
  CHECK(d.dbn->layer(0).config().seed == 3);
}

TEST_CASE("make_model refuses unknown types and bad hyperparameters, naming them",
          "[library][factory][errors]") {
  CRBM_BACKEND_UNDER_TEST(be);
  CHECK_THROWS_WITH(
      make_model(be, "lstm", {{"visible", "4"}}),
      Catch::Contains(
          "'lstm' is not one of crbm, style-crbm, gated-crbm, factored-crbm, fcrbm, cdbn"));
  CHECK_THROWS_WITH(make_model(be, "crbm", {}), Catch::Contains("needs hyperparameter 'visible'"));
  CHECK_THROWS_WITH(make_model(be, "crbm", {{"visible", "4"}, {"hidden", "many"}}),
                    Catch::Contains("'hidden' = 'many' is not a whole number"));
  CHECK_THROWS_WITH(make_model(be, "crbm", {{"visible", "4"}, {"order", "0"}}),
                    Catch::Contains("'order' = 0 is outside [1, 10000]"));
  CHECK_THROWS_WITH(make_model(be, "crbm", {{"visible", "4"}, {"factors", "10"}}),
                    Catch::Contains("'factors' is not one of a crbm's"));
  try {  // the same error, structured for a front end that adds its own names
    make_model(be, "crbm", {{"visible", "4"}, {"factors", "10"}});
    FAIL("make_model took a crbm with factors");
  } catch (const UnknownHyperparameter& e) {
    CHECK(e.name() == "factors");
    const auto& known = e.known();
    CHECK(std::find(known.begin(), known.end(), "hidden") != known.end());
    CHECK(std::find(known.begin(), known.end(), "factors") == known.end());
  }
  CHECK_THROWS_WITH(make_model(be, "crbm", {{"visible", "4"}, {"labels", "3"}}),
                    Catch::Contains("make a style-crbm"));
  CHECK_THROWS_WITH(make_model(be, "fcrbm", {{"visible", "4"}}),
                    Catch::Contains("needs hyperparameter 'labels'"));
  CHECK_THROWS_WITH(
      make_model(be, "fcrbm", {{"visible", "4"}, {"labels", "2"}, {"factors", "3,4"}}),
      Catch::Contains("not one factor count or three"));
  CHECK_THROWS_WITH(
      make_model(be, "fcrbm", {{"visible", "4"}, {"labels", "2"}, {"sharing", "some"}}),
      Catch::Contains("some"));
  CHECK_THROWS_WITH(make_model(be, "cdbn", {{"visible", "4"}, {"layer1.visible_type", "binary"}}),
                    Catch::Contains("gaussian visibles"));
  // A model file's set must be complete.
  Hyperparameters partial = small_fcrbm(2);
  CHECK_THROWS_WITH(make_model(be, "fcrbm", partial, HyperparameterSet::kComplete),
                    Catch::Contains("needs hyperparameter 'sharing'"));
}

TEST_CASE("label schedules: a style, a normalised blend, transitions that cross-fade, raw values",
          "[library][generation]") {
  const LabelSchedule one = LabelSchedule::style(3, 1);
  CHECK(one.at(0) == std::vector<float>{0, 1, 0});
  CHECK(one.at(1000) == std::vector<float>{0, 1, 0});
  const LabelSchedule blend = LabelSchedule::blend(3, {{0, 1.0}, {2, 3.0}});
  CHECK(blend.at(5) == std::vector<float>{0.25f, 0, 0.75f});
  CHECK(blend.dominant(0) == 2);
  // Style 0, then style 2 from frame 10 with a 4-frame cross-fade over frames 6-9.
  const LabelSchedule t = LabelSchedule::transition(3, {{10, 2}, {0, 0}}, 4);
  CHECK(t.at(5) == std::vector<float>{1, 0, 0});
  CHECK(t.at(6)[0] == Approx(0.8));
  CHECK(t.at(6)[2] == Approx(0.2));
  CHECK(t.at(9)[2] == Approx(0.8));
  CHECK(t.at(10) == std::vector<float>{0, 0, 1});
  CHECK(t.rows(5, 3).size() == 9);
  CHECK(LabelSchedule::values({0.3f, -2.0f}).at(7) == std::vector<float>{0.3f, -2.0f});
  CHECK(LabelSchedule().label_dim() == 0);
  CHECK(LabelSchedule().dominant(0) == -1);
  CHECK_THROWS_WITH(LabelSchedule::style(3, 3), Catch::Contains("outside [0, 3)"));
  CHECK_THROWS_WITH(LabelSchedule::blend(2, {{0, 0.0}}), Catch::Contains("must not all be 0"));
  CHECK_THROWS_WITH(LabelSchedule::blend(2, {{0, -1.0}}), Catch::Contains(">= 0"));
  CHECK_THROWS_WITH(LabelSchedule::transition(2, {}, 3), Catch::Contains("at least one key"));
  CHECK_THROWS_WITH(style_index({"walk", "run"}, "hop"),
                    Catch::Contains("the model's styles are: walk, run"));
}

TEST_CASE(
    "the Generator starts from the style's seed, continues, and its step() gives generate()'s "
    "frames",
    "[library][generation]") {
  CRBM_BACKEND_UNDER_TEST(be);
  ModelStack m = make_model(be, "fcrbm", small_fcrbm(2));
  const std::int64_t n = m.history_frames() * m.frame_dim();
  std::map<std::string, std::vector<float>> seeds = {
      {"a", std::vector<float>(static_cast<std::size_t>(n), 0.5f)},
      {"b", std::vector<float>(static_cast<std::size_t>(n), -0.5f)}};
  SamplerConfig sc;
  sc.gibbs_steps = 3;
  sc.seed = 11;
  const auto make = [&] { return Generator(m.layers(), {"a", "b"}, seeds, 2, sc); };
  Generator g = make();
  CHECK(g.seed_history() == seeds["a"]);  // the first style by default
  g.set_schedule(LabelSchedule::transition(2, {{0, 1}, {6, 0}}, 2));
  CHECK(g.seed_history() == seeds["b"]);  // the style of frame 0
  g.reseed();
  const auto first = g.generate(4), second = g.generate(4);
  CHECK(g.frames() == 8);
  // In one go, the same eight frames.
  Generator whole = make();
  whole.set_schedule(LabelSchedule::transition(2, {{0, 1}, {6, 0}}, 2));
  whole.reseed();
  const auto all = whole.generate(8);
  REQUIRE(all.size() == 2);
  std::vector<float> joined = first[0];
  joined.insert(joined.end(), second[0].begin(), second[0].end());
  CHECK(joined == all[0]);
  CHECK(all[0] != all[1]);  // the streams are independent
  // Frame by frame on the device, as the C API does.
  Generator streaming = make();
  streaming.set_schedule(LabelSchedule::transition(2, {{0, 1}, {6, 0}}, 2));
  streaming.reseed();
  for (int f = 0; f < 8; ++f) {
    streaming.step();
    const auto frame = be.download(streaming.frame());
    for (std::int64_t s = 0; s < 2; ++s) {
      for (std::int64_t j = 0; j < m.frame_dim(); ++j) {
        REQUIRE(frame[static_cast<std::size_t>(s * m.frame_dim() + j)] ==
                all[static_cast<std::size_t>(s)][static_cast<std::size_t>(f * m.frame_dim() + j)]);
      }
    }
  }
  CHECK_THROWS_WITH(g.set_schedule(LabelSchedule::style(3, 0)),
                    Catch::Contains("the model takes 2"));
  CHECK_THROWS_WITH(g.set_history({1.0f}), Catch::Contains("need " + std::to_string(n)));
  CHECK_THROWS_WITH(Generator(m.layers(), {"a"}, {}, 1, sc),
                    Catch::Contains("1 style names for 2 labels"));
  // A model without labels trained on labelled takes: the names are its seeds' only.
  ModelStack plain = make_model(be, "crbm", {{"visible", "4"}, {"hidden", "10"}, {"order", "3"}});
  const std::int64_t pn = plain.history_frames() * plain.frame_dim();
  Generator unlabelled(plain.layers(), {"a", "b"},
                       {{"b", std::vector<float>(static_cast<std::size_t>(pn), 1.0f)}}, 1, sc);
  CHECK(unlabelled.seed_history() == std::vector<float>(static_cast<std::size_t>(pn), 1.0f));
  CHECK(unlabelled.generate(3).front().size() == 3 * 4);
  CHECK_THROWS_WITH(unlabelled.set_schedule(LabelSchedule::style(2, 0)),
                    Catch::Contains("takes no style labels"));
}

TEST_CASE("seed_histories takes the middle of each style's first long-enough sequence",
          "[library][generation]") {
  HostSequence short_one{std::vector<float>(4, 9.0f), 2, 2, {}, 0, "short"};
  HostSequence walk{{0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5}, 6, 2, {}, 0, "walk"};
  const auto seeds = seed_histories({short_one, walk, walk}, {"walk", "walk", "run"}, 3);
  REQUIRE(seeds.size() == 2);
  CHECK(seeds.at("walk") == std::vector<float>{0, 0, 1, 1, 2, 2});  // from frame 6/2 - 3 = 0
  CHECK(seeds.at("run") == seeds.at("walk"));
  CHECK(seed_histories({walk}, {}, 2).at("") == std::vector<float>{1, 1, 2, 2});
}

TEST_CASE("MotionStream frame by frame gives the pipeline's whole clip, root path and all",
          "[library][motion]") {
  const MotionDataset d = synthetic_gait_dataset(1, 120, 3);
  for (const RootVelocity velocity : {RootVelocity::kRoot, RootVelocity::kFoot}) {
    INFO("root velocity " << root_velocity_name(velocity));
    FeaturePipeline p(d.pipeline.skeleton(), 1, -1, false, velocity);
    const std::vector<double> raw = p.raw_features(d.takes[0].motion);
    p.fit({raw});
    const std::vector<float> features = p.normalize(raw);
    const auto rows = static_cast<std::int64_t>(features.size()) / p.dim();
    RootOrigin end;
    const Motion whole =
        p.to_motion(p.denormalize(features), rows, RootOrigin{0.3, 1.0, -2.0}, 1.0 / 60, &end);
    MotionStream stream(p, 1.0 / 60, RootOrigin{0.3, 1.0, -2.0});
    stream.push_frames(features);
    const Motion& m = stream.motion();
    REQUIRE(m.frames == whole.frames);
    CHECK(m.frame_time == whole.frame_time);
    REQUIRE(m.values.size() == whole.values.size());
    for (std::size_t i = 0; i < m.values.size(); ++i)
      REQUIRE(m.values[i] == Approx(whole.values[i]).margin(1e-9));
    // Both say where the next frame starts, as advance() through every frame does.
    RootOrigin advanced{0.3, 1.0, -2.0};
    const std::vector<double> back = p.denormalize(features);
    for (std::int64_t f = 0; f < rows; ++f)
      advanced = p.advance(advanced, back.data() + f * p.raw_dim());
    for (const RootOrigin& o : {stream.origin(), end}) {
      CHECK(o.heading == Approx(advanced.heading).margin(1e-12));
      CHECK(o.x == Approx(advanced.x).margin(1e-9));
      CHECK(o.z == Approx(advanced.z).margin(1e-9));
      CHECK(o.anchor == advanced.anchor);
    }
    CHECK((advanced.anchor >= 0) == (velocity == RootVelocity::kFoot));
    // The same through all the rows in one call.
    const RootOrigin at_once = p.advance(RootOrigin{0.3, 1.0, -2.0}, back.data(), rows);
    CHECK(at_once.heading == advanced.heading);
    CHECK(at_once.x == advanced.x);
    CHECK(at_once.z == advanced.z);
    CHECK(at_once.anchor == advanced.anchor);
    CHECK_THROWS_WITH(stream.push_frames(std::vector<float>(3, 0.0f)),
                      Catch::Contains("not whole frames"));
  }
}

TEST_CASE("the training state goes into a file and back, and a mismatched one is refused",
          "[library][training][io]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const SequenceData data =
      upload_sequences(be, test::oscillator_sequences(1, 120, 2));  // 3 styles
  ModelStack m = make_model(be, "fcrbm", small_fcrbm(3));
  TrainingConfig t;
  t.epochs = 2;
  t.batch_size = 30;
  t.cd_steps = 1;
  Trainer trainer(*m.model, data, t);
  trainer.run();
  const TrainingState state = trainer.state();
  CHECK(state.epoch == 2);
  CHECK(state.increments.size() == m.model->parameters().size());
  SafetensorsFile file;
  put_training_state(file, state);
  const TrainingState back =
      get_training_state(parse_safetensors(serialize_safetensors(file), "mem"), "mem");
  CHECK(back.epoch == 2);
  CHECK(back.seed == state.seed);
  CHECK(back.learning_rate_scale == state.learning_rate_scale);
  REQUIRE(back.increments.size() == state.increments.size());
  Trainer again(*m.model, data, t);
  again.restore(back);
  CHECK(again.epoch() == 2);
  for (const auto& p : m.model->parameters()) {
    const auto it = std::find_if(state.increments.begin(), state.increments.end(),
                                 [&](const auto& i) { return i.name == p.name; });
    REQUIRE(it != state.increments.end());
    CHECK(be.download(p.increment) == it->values);
  }
  TrainingState wrong = state;
  wrong.increments.front().rows += 1;
  CHECK_THROWS_WITH(again.restore(wrong), Catch::Contains("the model needs"));
  wrong = state;
  wrong.increments.pop_back();
  CHECK_THROWS_WITH(again.restore(wrong), Catch::Contains("has no increment for parameter"));
  // A malformed start of the epoch before (kept for a go-back after a divergence) is refused
  // before anything is restored: the trainer keeps its epoch and its increments.
  REQUIRE(!state.previous_increments.empty());
  wrong = state;
  wrong.epoch = 1;
  for (auto& inc : wrong.increments)
    for (float& v : inc.values) v += 1.0f;
  wrong.previous_increments.back().cols += 1;
  CHECK_THROWS_WITH(again.restore(wrong), Catch::Contains("previous epoch's increment"));
  wrong.previous_increments = state.previous_increments;
  wrong.previous_values.pop_back();
  CHECK_THROWS_WITH(again.restore(wrong), Catch::Contains("has no previous epoch's value"));
  CHECK(again.epoch() == 2);
  for (const auto& p : m.model->parameters()) {
    const auto it = std::find_if(state.increments.begin(), state.increments.end(),
                                 [&](const auto& i) { return i.name == p.name; });
    CHECK(be.download(p.increment) == it->values);
  }
  SafetensorsFile empty;
  CHECK_THROWS_WITH(get_training_state(empty, "f"), Catch::Contains("not a checkpoint"));
}

TEST_CASE("the prediction report scores the model beside the baselines", "[library][evaluation]") {
  CRBM_BACKEND_UNDER_TEST(be);
  auto seqs = test::oscillator_sequences(2, 80, 2);  // 6 sequences of 3 styles
  ModelStack m = make_model(be, "fcrbm", small_fcrbm(3));
  PredictionOptions o;
  o.gibbs_steps = 2;
  o.chains = 2;
  const PredictionReport r = evaluate_prediction(m, seqs, o);
  CHECK(r.dims == 4);
  CHECK(r.frames == 6 * (80 - 3));
  REQUIRE(r.rows.size() == 6);
  CHECK(r.rows[0].predictor == "previous frame");
  CHECK(r.rows[1].predictor == "AR(3) least squares, leave one sequence out");
  CHECK(r.rows[4].predictor == "fcrbm, mean of 2 chains");
  CHECK(r.features.empty());  // predict_data names them from a model's pipeline
  for (const auto& row : r.rows) {
    INFO(row.predictor);
    CHECK(std::isfinite(row.score.mean_sum_squared));
    CHECK(row.score.frames == r.frames);
    // The error per dimension: its squares add up to the summed error.
    REQUIRE(row.score.rms_per_dim.size() == 4);
    double sum = 0;
    for (double v : row.score.rms_per_dim) sum += v * v;
    CHECK(sum == Approx(row.score.mean_sum_squared).epsilon(1e-9));
  }
  // The JSON carries the names (none here) and each row's errors per dimension.
  const std::string json = prediction_report_json(r);
  CHECK_THAT(json,
             Catch::StartsWith("{\"frames\": 462, \"dims\": 4, \"features\": [], \"results\": ["));
  CHECK_THAT(json, Catch::Contains("\"rms_per_dim\": ["));
  PredictionReport named = r;
  named.features = {"a.x", "a.\"y", "b", "c"};
  CHECK_THAT(prediction_report_json(named),
             Catch::Contains("\"features\": [\"a.x\", \"a.\\\"y\", \"b\", \"c\"]"));
  // On smooth oscillators the least-squares AR beats the previous frame.
  CHECK(r.rows[1].score.mean_sum_squared < r.rows[0].score.mean_sum_squared);
  // A stored fit (a model file's) is used by default, and gives --ar-data's figure for the same
  // data.
  PredictionOptions stored = o, given = o;
  const auto train = test::oscillator_sequences(2, 200, 9);
  stored.ar_coefficients = AutoregressiveBaseline(train, 3).coefficients();
  given.ar_training = train;
  const PredictionReport with_stored = evaluate_prediction(m, seqs, stored),
                         with_given = evaluate_prediction(m, seqs, given);
  CHECK(with_stored.rows[1].predictor == "AR(3) least squares, fitted on the training data");
  CHECK(with_stored.rows[1].score.mean_sum_squared ==
        Approx(with_given.rows[1].score.mean_sum_squared).epsilon(1e-12));
  // Leave-one-out on too little data says so.
  const auto tiny = test::oscillator_sequences(1, 20, 2);
  CHECK_THAT(evaluate_prediction(m, tiny, o).rows[1].predictor, Catch::Contains("unreliable: "));
  // Labels for the model by style name, and data that does not fit.
  const auto relabelled = with_model_labels(test::without_labels(seqs),
                                            {"b", "a", "c", "a", "b", "c"}, {"a", "b", "c"}, 3);
  CHECK(relabelled[0].labels[1] == 1.0f);
  CHECK(relabelled[1].labels[0] == 1.0f);
  CHECK(relabelled[2].labels[2] == 1.0f);
  CHECK(with_model_labels(seqs, {}, {}, 0)[0].labels.empty());
  CHECK_THROWS_WITH(with_model_labels(seqs, {"a", "d", "a", "a", "a", "a"}, {"a", "b", "c"}, 3),
                    Catch::Contains("unknown style 'd'"));
  CHECK_THROWS_WITH(evaluate_prediction(m, test::without_labels(seqs), o),
                    Catch::Contains("label values per frame"));
}

TEST_CASE("continuing a clip: its last frames are the history and the root goes on from its end",
          "[library][generation][motion]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const MotionDataset d = synthetic_gait_dataset(1, 200, 4);
  for (const RootVelocity velocity : {RootVelocity::kRoot, RootVelocity::kFoot}) {
    INFO("root velocity " << root_velocity_name(velocity));
    FeaturePipeline p(d.pipeline.skeleton(), 1, -1, false, velocity);
    std::vector<std::vector<double>> raws;
    for (const Take& t : d.takes) raws.push_back(p.raw_features(t.motion));
    p.fit(raws);
    ModelBundle b;
    static_cast<ModelStack&>(b) = make_model(be, "fcrbm",
                                             {{"visible", std::to_string(p.dim())},
                                              {"labels", std::to_string(d.styles.size())},
                                              {"order", "3"},
                                              {"hidden", "20"},
                                              {"factors", "10"},
                                              {"style_features", "4"}});
    b.has_pipeline = true;
    b.pipeline = p;
    b.styles = d.styles;
    const Motion& take = d.takes[1].motion;
    b.info["frame_time"] = std::to_string(take.frame_time);
    Motion clip = take;  // its first 120 frames
    clip.frames = 120;
    clip.values.resize(static_cast<std::size_t>(120 * take.skeleton.channel_count));
    const ModelBundle::Continuation c = b.continuation(clip);
    const auto features = p.normalize(p.raw_features(clip));
    REQUIRE(c.history.size() == static_cast<std::size_t>(3 * p.dim()));
    CHECK(std::equal(c.history.begin(), c.history.end(),
                     features.end() - static_cast<std::ptrdiff_t>(c.history.size())));
    CHECK(c.clip.frames == 120);
    // The take's own next frames, pushed after the clip from the continuation's origin, give the
    // take back: position and heading carry on (to within the take's change of velocity in a
    // frame).
    const auto all = p.normalize(p.raw_features(take));
    MotionStream stream = b.motion_stream(c.origin, &c.clip);
    stream.push_frames(std::vector<float>(all.begin() + 120 * p.dim(), all.end()));
    REQUIRE(stream.motion().frames == 200);
    const auto want = world_positions(take), got = world_positions(stream.motion());
    REQUIRE(want.size() == got.size());
    double worst = 0;
    for (std::size_t i = 0; i < want.size(); ++i)
      worst = std::max(worst, std::fabs(want[i] - got[i]));
    INFO("largest difference of a joint position: " << worst << " cm");
    CHECK(worst < 3.0);  // 80 frames of a walk at ~190 cm/s, ~6 cm a frame
    // Without --prepend's clip the stream starts at the clip's end, not at the origin.
    const MotionStream alone = b.motion_stream(c.origin);
    CHECK(std::hypot(c.origin.x, c.origin.z) > 100);
    CHECK(alone.motion().frames == 0);
    CHECK_THROWS_WITH(
        b.continuation(Motion{
            take.skeleton, take.frame_time, 2,
            std::vector<double>(static_cast<std::size_t>(2 * take.skeleton.channel_count), 0.0)}),
        Catch::Contains("fewer than the 3 frames"));
  }
}

TEST_CASE("hiddens held at their training mean add E[h] W^T to the dynamic biases alone",
          "[library][evaluation]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const auto seqs = test::without_labels(test::oscillator_sequences(1, 120, 5));
  ModelStack m =
      make_model(be, "crbm", {{"visible", "4"}, {"hidden", "12"}, {"order", "3"}, {"seed", "2"}});
  const SequenceData data = upload_sequences(be, seqs);
  const auto frames = data.valid_frames(3);
  const std::vector<float> mean = mean_hidden_activation(*m.model, data, frames);
  REQUIRE(mean.size() == 12);
  for (float v : mean) {
    CHECK(v > 0.0f);
    CHECK(v < 1.0f);
  }
  const auto n = static_cast<std::int64_t>(frames.size());
  Tensor off = be.alloc(n, 4), held = be.alloc(n, 4);
  predict_autoregressive_part(*m.model, data, frames, off);
  predict_with_fixed_hiddens(*m.model, data, frames, mean, held);
  const auto a = be.download(off), b = be.download(held);
  // W is D x H: the difference of the two is the same row h W^T for every frame.
  const auto w = be.download(m.model->parameters().front().value);
  REQUIRE(m.model->parameters().front().name == "W");
  for (std::int64_t f = 0; f < n; f += 17) {
    for (int i = 0; i < 4; ++i) {
      double expect = 0;
      for (int j = 0; j < 12; ++j)
        expect +=
            double(w[static_cast<std::size_t>(i * 12 + j)]) * mean[static_cast<std::size_t>(j)];
      CHECK(b[static_cast<std::size_t>(f * 4 + i)] - a[static_cast<std::size_t>(f * 4 + i)] ==
            Approx(expect).margin(1e-5));
    }
  }
  CHECK_THROWS_WITH(predict_with_fixed_hiddens(*m.model, data, frames, {0.5f}, held),
                    Catch::Contains("1 hidden values for 12"));
  // The report's row, given the training data.
  PredictionOptions o;
  o.gibbs_steps = 1;
  o.chains = 1;
  o.training = seqs;
  const PredictionReport r = evaluate_prediction(m, seqs, o);
  CHECK(r.rows.back().predictor == "crbm, hiddens at their training mean");
}

TEST_CASE(
    "initialise_autoregression starts A and a at the least-squares fit: with the hiddens off the "
    "model predicts as AR(n)",
    "[library][training]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const auto seqs = test::oscillator_sequences(2, 90, 4);  // 6 sequences of 3 styles
  const AutoregressiveBaseline fit(seqs, 3);
  const SequenceData data = upload_sequences(be, seqs);
  const auto frames = data.valid_frames(3);
  const auto truth = be.download(data.frames);
  const auto want = fit.predict(truth, frames);
  const auto n = static_cast<std::int64_t>(frames.size());
  Tensor out = be.alloc(n, 4);
  Hyperparameters linear = small_fcrbm(3);
  linear["linear_autoregression"] = "1";
  const std::vector<std::pair<std::string, Hyperparameters>> models = {
      {"crbm", {{"visible", "4"}, {"hidden", "12"}, {"order", "3"}, {"seed", "2"}}},
      {"style-crbm",
       {{"visible", "4"}, {"hidden", "12"}, {"order", "3"}, {"labels", "3"}, {"seed", "2"}}},
      {"fcrbm", linear}};
  for (const auto& [type, hyper] : models) {
    INFO(type);
    ModelStack m = make_model(be, type, hyper);
    // Style-as-bias adds its label rows Lv to the mean: take them out, as the fit has none.
    if (type == "style-crbm") be.fill(m.model->parameter("Lv").value, 0.0f);
    // The factored autoregressive path too (its Av is its own with the default sharing).
    if (type == "fcrbm") be.fill(m.model->parameter("Av").value, 0.0f);
    initialise_autoregression(*m.model, fit);
    SequenceData d = type == "crbm" ? upload_sequences(be, test::without_labels(seqs))
                                    : upload_sequences(be, seqs);
    predict_autoregressive_part(*m.model, d, frames, out);
    const auto got = be.download(out);
    double worst = 0;
    for (std::size_t i = 0; i < got.size(); ++i)
      worst = std::max(worst, std::fabs(double(got[i]) - double(want[i])));
    INFO("worst difference from the fit " << worst);
    CHECK(worst < 1e-4);
  }
  // A model without an unfactored term, and a fit of another order, are refused.
  ModelStack plain = make_model(be, "fcrbm", small_fcrbm(3));
  CHECK_THROWS_WITH(initialise_autoregression(*plain.model, fit), Catch::Contains("--linear-ar"));
  ModelStack crbm = make_model(be, "crbm", {{"visible", "4"}, {"order", "2"}});
  CHECK_THROWS_WITH(initialise_autoregression(*crbm.model, fit),
                    Catch::Contains("a fit of order 3"));
  // The term's hyperparameter is 0 or 1.
  Hyperparameters bad = linear;
  bad["linear_autoregression"] = "2";
  CHECK_THROWS_WITH(make_model(be, "fcrbm", bad), Catch::Contains("linear_autoregression"));
}

TEST_CASE(
    "the validation monitor scores held-out frames, keeps the best epoch's parameters and puts "
    "them back",
    "[library][training][evaluation]") {
  CRBM_BACKEND_UNDER_TEST(be);
  const auto train = test::oscillator_sequences(2, 120, 3),
             held = test::oscillator_sequences(1, 80, 11);
  ModelStack m = make_model(be, "fcrbm", small_fcrbm(3));
  const SequenceData data = upload_sequences(be, train);
  TrainingConfig tc = TrainingConfig::for_model("fcrbm");
  tc.epochs = 6;
  tc.cd_steps = 2;
  tc.past_noise = 0;
  Trainer trainer(*m.model, data, tc);
  ValidationMonitor monitor(*m.model, held);
  CHECK(monitor.frames() == 3 * (80 - 3));
  CHECK(monitor.best_epoch() == -1);
  CHECK_THROWS_WITH(monitor.restore_best(), Catch::Contains("nothing recorded"));
  const double before = monitor.score();
  CHECK(monitor.score() == before);  // a fixed seed: the same parameters score the same
  trainer.run([&](const EpochReport& r) {
    monitor.record(r.epoch);
    return true;
  });
  REQUIRE(monitor.curve().size() == 6);
  double best = monitor.curve().front().second;
  for (const auto& [epoch, score] : monitor.curve()) best = std::min(best, score);
  CHECK(monitor.best_score() == best);
  CHECK(monitor.records_since_best() == 6 - monitor.best_epoch());
  // Spoil the parameters, then restore: the best epoch's score comes back exactly.
  for (auto& p : m.model->parameters()) be.fill(p.value, 0.25f);
  CHECK(monitor.score() != best);
  monitor.restore_best();
  CHECK(monitor.score() == best);
  // Data that does not fit the model is refused.
  CHECK_THROWS_WITH(ValidationMonitor(*m.model, test::without_labels(held)),
                    Catch::Contains("label values per frame"));
  CHECK_THROWS_WITH(ValidationMonitor(*m.model, test::oscillator_sequences(1, 3, 2)),
                    Catch::Contains("history"));
}
