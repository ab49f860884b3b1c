// The side-by-side comparison of model types (`crbm compare`): every type trained under one budget,
// then one-step prediction of held-out takes per style beside the baselines, and for the
// style-aware models whether generated styles can be told apart, their speed and the smoothness
// of a transition.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"
#include "crbm/generation.hpp"
#include "crbm/motion/kinematics.hpp"
#include "crbm/motion_quality.hpp"

namespace crbm {
namespace {

// Scores predictions of `frames` of `data`, overall and per style of the take a frame is in.
StyleScores score_by_style(const std::vector<float>& pred, const std::vector<float>& truth,
                           const SequenceData& data, const std::vector<std::int32_t>& frames,
                           const std::vector<int>& take_style, std::size_t styles) {
  const std::int64_t d = data.dim();
  StyleScores s;
  s.all = score_predictions(pred, truth, d, frames).mean_sum_squared;
  std::vector<double> sum(styles, 0.0);
  std::vector<std::int64_t> count(styles, 0);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    std::size_t take = 0;
    while (take + 1 < data.starts.size() && frames[k] >= data.starts[take + 1]) ++take;
    double e = 0;
    for (std::int64_t j = 0; j < d; ++j) {
      const double diff =
          double(pred[k * static_cast<std::size_t>(d) + static_cast<std::size_t>(j)]) -
          truth[static_cast<std::size_t>(frames[k]) * static_cast<std::size_t>(d) +
                static_cast<std::size_t>(j)];
      e += diff * diff;
    }
    const auto st = static_cast<std::size_t>(take_style[take]);
    sum[st] += e;
    ++count[st];
  }
  for (std::size_t st = 0; st < styles; ++st)
    s.per_style.push_back(count[st] ? sum[st] / double(count[st]) : NAN);
  return s;
}

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / double(v.size());
}

// The hyperparameters of a `type` under the comparison's budget.
Hyperparameters hyperparameters_for(const std::string& type, const ComparisonConfig& o,
                                    std::int64_t dim, std::int64_t styles) {
  Hyperparameters h = {{"visible", std::to_string(dim)},
                       {"seed", std::to_string(o.seed)},
                       {"hidden", std::to_string(o.hidden)},
                       {"order", std::to_string(o.order)}};
  if (model_type_takes_labels(type)) h["labels"] = std::to_string(styles);
  if (type == "fcrbm" || type == "factored-crbm") {
    std::ostringstream scale;
    scale.precision(9);
    scale << o.init_scale;
    h["factors"] = std::to_string(o.factors);
    h["style_features"] = std::to_string(o.style_features);
    h["init_scale"] = scale.str();
  }
  return h;
}

}  // namespace

ComparisonReport compare_models(Backend& be, const MotionDataset& all, const ComparisonConfig& o,
                                const ComparisonProgress& progress) {
  if (all.styles.size() < 2) {
    throw InvalidArgument(
        "a comparison needs BVH takes labelled with at least two styles (--labels, "
        "--label-pattern, --style)");
  }
  for (const auto& type : o.models) {
    if (type == "cdbn" ||
        (!model_type_takes_labels(type) && type != "crbm" && type != "factored-crbm")) {
      throw InvalidArgument(
          "a comparison takes crbm, style-crbm, gated-crbm, factored-crbm and fcrbm, not '" + type +
          "'");
    }
  }
  ComparisonReport report;
  report.styles = all.styles;
  const std::size_t styles = all.styles.size();
  // Held out for prediction: the last take of every style that has more than one.
  std::vector<int> takes_of(styles, 0), seen(styles, 0);
  for (const auto& t : all.takes) ++takes_of[static_cast<std::size_t>(t.style)];
  // (Named members, not a structured binding: C++17 does not let a lambda below capture one.)
  const auto parts = all.split([&](const Take& t) {
    const auto st = static_cast<std::size_t>(t.style);
    return takes_of[st] > 1 && ++seen[st] == takes_of[st];
  });
  const MotionDataset& train = parts.first;
  const MotionDataset& test = parts.second;
  const std::int64_t d = all.pipeline.dim();
  const double frame_time = all.takes.front().motion.frame_time * all.pipeline.downsample_factor();

  // The data's measures (motion_quality.hpp, as `crbm evaluate` takes them): each style's mean
  // horizontal root speed over all its takes, the largest joint step, and the style classifier
  // fitted on the training takes.
  double data_largest = 0;
  std::vector<double> style_speed(styles, 0.0);
  std::vector<int> style_takes(styles, 0);
  for (const auto& take : all.takes) {
    const MotionMeasures m =
        measure_motion(downsample(take.motion, all.pipeline.downsample_factor()));
    data_largest = std::max(data_largest, m.max_joint_step);
    style_speed[static_cast<std::size_t>(take.style)] += m.root_speed;
    ++style_takes[static_cast<std::size_t>(take.style)];
  }
  for (std::size_t s = 0; s < styles; ++s) style_speed[s] /= double(std::max(1, style_takes[s]));
  std::vector<std::vector<std::vector<double>>> train_windows;
  std::vector<int> train_style;
  for (const auto& take : train.takes) {
    const Motion m = downsample(take.motion, all.pipeline.downsample_factor());
    train_windows.push_back(style_windows(
        m, measure_motion(m), std::max<std::int64_t>(4, std::lround(1.0 / frame_time))));
    train_style.push_back(take.style);
  }
  const StyleClassifier classifier(train_windows, train_style, static_cast<int>(styles));
  const std::vector<HostSequence> train_seqs = train.sequences(), test_seqs = test.sequences();
  std::vector<int> test_style;
  for (const auto& t : test.takes) test_style.push_back(t.style);

  const auto unlabelled = [](std::vector<HostSequence> seqs) {
    for (auto& s : seqs) {
      s.labels.clear();
      s.label_dim = 0;
    }
    return seqs;
  };
  const SequenceData train_l = upload_sequences(be, train_seqs),
                     test_l = upload_sequences(be, test_seqs);
  const SequenceData train_u = upload_sequences(be, unlabelled(train_seqs)),
                     test_u = upload_sequences(be, unlabelled(test_seqs));
  const auto frames = test_l.valid_frames(o.order);
  if (frames.empty()) throw InvalidArgument("the held-out takes are shorter than the order");
  const auto truth = be.download(test_l.frames);

  // Baselines.
  auto& rows = report.rows;
  ComparisonRow prev;
  prev.name = "previous frame";
  prev.mean_field = score_by_style(previous_frame_predictions(truth, d, frames), truth, test_l,
                                   frames, test_style, styles);
  ComparisonRow ar;
  ar.name = "AR(" + std::to_string(o.order) + ") least squares";
  ar.parameters = (o.order * d + 1) * d;
  ar.mean_field = score_by_style(AutoregressiveBaseline(train_seqs, o.order).predict(truth, frames),
                                 truth, test_l, frames, test_style, styles);
  rows.push_back(prev);
  rows.push_back(ar);

  Tensor out = be.alloc(static_cast<std::int64_t>(frames.size()), d);
  for (const std::string& type : o.models) {
    ModelStack b =
        make_model(be, type, hyperparameters_for(type, o, d, static_cast<std::int64_t>(styles)));
    if (!b.model)
      throw InvalidArgument("compare_models: a " + type + " is not one of the single-model types");
    Model& m = *b.model;
    const bool styled = m.label_dim() > 0;
    TrainingConfig tc = TrainingConfig::for_model(type);
    tc.epochs = o.epochs;
    tc.cd_steps = o.cd;
    tc.batch_size = o.batch;
    tc.past_noise = o.past_noise;
    tc.average_epochs = o.average_epochs;
    tc.seed = o.seed;
    tc.validate();
    const SequenceData& tr = styled ? train_l : train_u;
    const SequenceData& te = styled ? test_l : test_u;
    Trainer trainer(m, tr, tc, train.balanced_frames(train_seqs, m.order()));
    const auto start = std::chrono::steady_clock::now();
    bool stopped = false;
    trainer.run([&](const EpochReport& r) {
      stopped = progress && !progress(type, r);
      return !stopped;
    });
    if (stopped) {
      report.interrupted = true;
      return report;
    }
    ComparisonRow row;
    row.name = type;
    row.styled = styled;
    row.parameters = m.parameter_count();
    row.train_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    SamplerConfig sc = SamplerConfig::for_model(type);
    sc.seed = o.seed;
    SamplerConfig mf = sc;
    mf.gibbs_steps = 0;
    predict_frames(b.layers(), te, frames, mf, out);
    row.mean_field = score_by_style(be.download(out), truth, te, frames, test_style, styles);
    predict_frames(b.layers(), te, frames, sc, out);
    row.chain = score_by_style(be.download(out), truth, te, frames, test_style, styles);

    if (styled) {
      // One stream per style, each from the middle of its style's first training take.
      const auto train_frames = be.download(tr.frames);
      const auto history_of = [&](std::size_t style) {
        std::size_t take = 0;
        while (train.takes[take].style != static_cast<int>(style)) ++take;
        const std::int64_t at =
            tr.starts[take] + std::max<std::int64_t>(0, tr.lengths[take] / 2 - m.order());
        return std::vector<float>(train_frames.begin() + at * d,
                                  train_frames.begin() + (at + m.order()) * d);
      };
      const auto S = static_cast<std::int64_t>(styles);
      Sampler sampler(m, S, sc);
      std::vector<float> history, schedule(static_cast<std::size_t>(o.frames * S * S), 0.0f);
      for (std::size_t s = 0; s < styles; ++s) {
        const auto h = history_of(s);
        history.insert(history.end(), h.begin(), h.end());
      }
      for (std::int64_t f = 0; f < o.frames; ++f)
        for (std::int64_t s = 0; s < S; ++s)
          schedule[static_cast<std::size_t>((f * S + s) * S + s)] = 1.0f;
      sampler.set_history(history);
      Tensor labels = be.alloc(o.frames, S * S), gen = be.alloc(o.frames, S * d);
      be.upload(labels, schedule.data(), schedule.size());
      sampler.generate(o.frames, labels, gen);
      const auto g = be.download(gen);
      std::vector<double> speed_errors;
      for (std::size_t s = 0; s < styles; ++s) {
        std::vector<float> clip;
        for (std::int64_t f = 0; f < o.frames; ++f) {
          const auto row_start = g.begin() + (f * S + static_cast<std::int64_t>(s)) * d;
          clip.insert(clip.end(), row_start, row_start + d);
        }
        for (float v : clip) {
          if (!std::isfinite(v)) throw Error(type + " generated NaN or Inf");
        }
        const Motion motion = all.pipeline.to_motion(all.pipeline.denormalize(clip), o.frames,
                                                     RootOrigin{}, frame_time);
        const MotionMeasures measured = measure_motion(motion);
        const std::int64_t window = std::max<std::int64_t>(4, std::lround(1.0 / frame_time));
        row.recognised +=
            classifier.classify(style_windows(motion, measured, window)) == static_cast<int>(s);
        speed_errors.push_back(std::fabs(measured.root_speed - style_speed[s]) / style_speed[s]);
      }
      row.speed_error = mean_of(speed_errors);
      // A transition from the first style to the last, cross-faded over 60 frames at mid-clip.
      Sampler one(m, 1, sc);
      one.set_history(history_of(0));
      std::vector<float> fade(static_cast<std::size_t>(o.frames * S), 0.0f);
      const std::int64_t mid = o.frames / 2, width = std::min<std::int64_t>(60, o.frames / 2);
      for (std::int64_t f = 0; f < o.frames; ++f) {
        const float a = std::clamp(float(f - (mid - width)) / float(width), 0.0f, 1.0f);
        fade[static_cast<std::size_t>(f * S)] = 1 - a;
        fade[static_cast<std::size_t>(f * S + S - 1)] += a;
      }
      Tensor fl = be.alloc(o.frames, S), fo = be.alloc(o.frames, d);
      be.upload(fl, fade.data(), fade.size());
      one.generate(o.frames, fl, fo);
      const auto tf = be.download(fo);
      const Motion motion =
          all.pipeline.to_motion(all.pipeline.denormalize(tf), o.frames, RootOrigin{}, frame_time);
      row.transition_jump = measure_motion(motion).max_joint_step / data_largest;
    }
    rows.push_back(row);
  }

  report.train_takes = train.takes.size();
  report.test_takes = test.takes.size();
  report.test_frames = frames.size();
  return report;
}

}  // namespace crbm
