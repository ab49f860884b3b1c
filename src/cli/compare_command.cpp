// crbm compare: every model type trained under one budget on one labelled BVH set, side by side:
// size, training time, one-step prediction on held-out takes (per style and overall) beside the
// previous-frame and AR(n) baselines, and for the style-aware models how well generated styles
// can be told apart and how smoothly a transition moves.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>

#include "commands.hpp"
#include "common.hpp"
#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"
#include "crbm/generation.hpp"
#include "crbm/motion/kinematics.hpp"
#include "model_setup.hpp"

namespace crbm::cli {
namespace {

struct CompareOptions {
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
  std::uint64_t seed = 1;
  std::int64_t frames = 600;
  bool json = false;
  bool quiet = false;
};

struct Scores {  // mean over frames of the summed squared error, overall and per style
  double all = 0;
  std::vector<double> per_style;
};

struct Row {
  std::string name;
  std::int64_t parameters = 0;
  double train_seconds = 0;
  Scores mean_field, chain;
  bool styled = false;
  int recognised = 0;               // generated styles nearest to their own data's statistics
  double speed_error = 0;           // mean |generated - data| mean joint step, relative
  double transition_jump = 0;       // largest step in a transition / the data's largest step
};

// Scores predictions of `frames` of `data`, overall and per style of the take a frame is in.
Scores score_by_style(const std::vector<float>& pred, const std::vector<float>& truth, const SequenceData& data,
                      const std::vector<std::int32_t>& frames, const std::vector<int>& take_style, std::size_t styles) {
  const std::int64_t d = data.dim();
  Scores s;
  s.all = score_predictions(pred, truth, d, frames).mean_sum_squared;
  std::vector<double> sum(styles, 0.0);
  std::vector<std::int64_t> count(styles, 0);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    std::size_t take = 0;
    while (take + 1 < data.starts.size() && frames[k] >= data.starts[take + 1]) ++take;
    double e = 0;
    for (std::int64_t j = 0; j < d; ++j) {
      const double diff = double(pred[k * static_cast<std::size_t>(d) + static_cast<std::size_t>(j)]) -
                          truth[static_cast<std::size_t>(frames[k]) * static_cast<std::size_t>(d) + static_cast<std::size_t>(j)];
      e += diff * diff;
    }
    const auto st = static_cast<std::size_t>(take_style[take]);
    sum[st] += e;
    ++count[st];
  }
  for (std::size_t st = 0; st < styles; ++st) s.per_style.push_back(count[st] ? sum[st] / double(count[st]) : NAN);
  return s;
}

// Per-dimension mean and standard deviation of a clip of normalised features (frames x D): the
// descriptor by which a generated clip is matched to the data's styles.
std::vector<double> describe(const std::vector<float>& f, std::int64_t d) {
  const std::size_t n = f.size() / static_cast<std::size_t>(d);
  std::vector<double> mean(static_cast<std::size_t>(d), 0.0), sd(static_cast<std::size_t>(d), 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < static_cast<std::size_t>(d); ++j) mean[j] += f[i * static_cast<std::size_t>(d) + j] / double(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < static_cast<std::size_t>(d); ++j) {
      const double x = f[i * static_cast<std::size_t>(d) + j] - mean[j];
      sd[j] += x * x / double(n);
    }
  for (auto& v : sd) v = std::sqrt(v);
  mean.insert(mean.end(), sd.begin(), sd.end());
  return mean;
}

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / double(v.size());
}

int run_compare(const CompareOptions& o, const DataOptions& dop, const std::string& backend_name) {
  install_interrupt_handler();
  auto backend = make_backend(backend_name);
  Backend& be = *backend;
  const LoadedData loaded = load_data(dop, nullptr, "");
  if (!loaded.motion || loaded.styles.size() < 2) {
    throw InvalidArgument("crbm compare needs BVH takes labelled with at least two styles (--labels, --label-pattern, --style)");
  }
  const MotionDataset& all = loaded.dataset;
  const std::size_t styles = all.styles.size();
  // Held out for prediction: the last take of every style that has more than one.
  std::vector<int> takes_of(styles, 0), seen(styles, 0);
  for (const auto& t : all.takes) ++takes_of[static_cast<std::size_t>(t.style)];
  auto [train, test] = all.split([&](const Take& t) {
    const auto st = static_cast<std::size_t>(t.style);
    return takes_of[st] > 1 && ++seen[st] == takes_of[st];
  });
  const std::int64_t d = all.pipeline.dim();
  const int root = all.pipeline.body_root();
  const double frame_time = all.takes.front().motion.frame_time * all.pipeline.downsample_factor();

  // The data's joint speeds (relative to the body root) and per-style descriptors.
  double data_largest = 0;
  std::vector<double> style_speed(styles, 0.0);
  std::vector<std::int64_t> style_steps(styles, 0);
  for (const auto& take : all.takes) {
    for (double s : largest_joint_steps(downsample(take.motion, all.pipeline.downsample_factor()), root)) {
      data_largest = std::max(data_largest, s);
      style_speed[static_cast<std::size_t>(take.style)] += s;
      ++style_steps[static_cast<std::size_t>(take.style)];
    }
  }
  for (std::size_t s = 0; s < styles; ++s) style_speed[s] /= double(std::max<std::int64_t>(1, style_steps[s]));
  const std::vector<HostSequence> train_seqs = train.sequences(), test_seqs = test.sequences();
  std::vector<std::vector<double>> style_descriptor(styles);
  {
    std::vector<std::vector<float>> pooled(styles);
    for (std::size_t i = 0; i < train_seqs.size(); ++i) {
      auto& p = pooled[static_cast<std::size_t>(train.takes[i].style)];
      p.insert(p.end(), train_seqs[i].frames.begin(), train_seqs[i].frames.end());
    }
    for (std::size_t s = 0; s < styles; ++s) style_descriptor[s] = describe(pooled[s], d);
  }
  std::vector<int> test_style;
  for (const auto& t : test.takes) test_style.push_back(t.style);

  const auto unlabelled = [](std::vector<HostSequence> seqs) {
    for (auto& s : seqs) {
      s.labels.clear();
      s.label_dim = 0;
    }
    return seqs;
  };
  const SequenceData train_l = upload_sequences(be, train_seqs), test_l = upload_sequences(be, test_seqs);
  const SequenceData train_u = upload_sequences(be, unlabelled(train_seqs)), test_u = upload_sequences(be, unlabelled(test_seqs));
  const auto frames = test_l.valid_frames(o.order);
  if (frames.empty()) throw InvalidArgument("the held-out takes are shorter than the order");
  const auto truth = be.download(test_l.frames);

  // Baselines.
  std::vector<Row> rows;
  Row prev;
  prev.name = "previous frame";
  prev.mean_field = score_by_style(previous_frame_predictions(truth, d, frames), truth, test_l, frames, test_style, styles);
  Row ar;
  ar.name = "AR(" + std::to_string(o.order) + ") least squares";
  ar.parameters = (o.order * d + 1) * d;
  ar.mean_field = score_by_style(AutoregressiveBaseline(train_seqs, o.order).predict(truth, frames), truth, test_l,
                                 frames, test_style, styles);
  rows.push_back(prev);
  rows.push_back(ar);

  Tensor out = be.alloc(static_cast<std::int64_t>(frames.size()), d);
  Progress progress(o.quiet || o.json);
  for (const std::string& type : o.models) {
    ModelOptions mo;
    mo.type = type;
    mo.hidden = o.hidden;
    mo.order = o.order;
    mo.factors = o.factors;
    mo.style_features = o.style_features;
    mo.init_scale = o.init_scale;
    ModelBundle b = make_bundle(be, mo, d, static_cast<std::int64_t>(styles), o.seed);
    Model& m = *b.model;
    const bool styled = m.label_dim() > 0;
    TrainOptions to;
    to.epochs = o.epochs;
    to.cd = o.cd;
    to.batch = o.batch;
    to.past_noise = o.past_noise;
    to.seed = o.seed;
    const SequenceData& tr = styled ? train_l : train_u;
    const SequenceData& te = styled ? test_l : test_u;
    Trainer trainer(m, tr, training_config(type, to), train.balanced_frames(tr, m.order()));
    const auto start = std::chrono::steady_clock::now();
    trainer.run([&](const EpochReport& r) {
      progress.epoch(type, r);
      return !g_interrupted;
    });
    progress.done();
    if (g_interrupted) return 130;
    Row row;
    row.name = type;
    row.styled = styled;
    row.parameters = m.parameter_count();
    row.train_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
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
        const std::int64_t at = tr.starts[take] + std::max<std::int64_t>(0, tr.lengths[take] / 2 - m.order());
        return std::vector<float>(train_frames.begin() + at * d, train_frames.begin() + (at + m.order()) * d);
      };
      const auto S = static_cast<std::int64_t>(styles);
      Sampler sampler(m, S, sc);
      std::vector<float> history, schedule(static_cast<std::size_t>(o.frames * S * S), 0.0f);
      for (std::size_t s = 0; s < styles; ++s) {
        const auto h = history_of(s);
        history.insert(history.end(), h.begin(), h.end());
      }
      for (std::int64_t f = 0; f < o.frames; ++f)
        for (std::int64_t s = 0; s < S; ++s) schedule[static_cast<std::size_t>((f * S + s) * S + s)] = 1.0f;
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
        const auto desc = describe(clip, d);
        std::size_t nearest = 0;
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < styles; ++k) {
          double dist = 0;
          for (std::size_t j = 0; j < desc.size(); ++j) dist += (desc[j] - style_descriptor[k][j]) * (desc[j] - style_descriptor[k][j]);
          if (dist < best) best = dist, nearest = k;
        }
        row.recognised += nearest == s;
        const Motion motion = all.pipeline.to_motion(all.pipeline.denormalize(clip), o.frames, RootOrigin{}, frame_time);
        speed_errors.push_back(std::fabs(mean_of(largest_joint_steps(motion, root)) - style_speed[s]) / style_speed[s]);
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
      const Motion motion = all.pipeline.to_motion(all.pipeline.denormalize(tf), o.frames, RootOrigin{}, frame_time);
      const auto steps = largest_joint_steps(motion, root);
      row.transition_jump = *std::max_element(steps.begin(), steps.end()) / data_largest;
    }
    rows.push_back(row);
  }

  // ---- report ----------------------------------------------------------------------------------
  if (o.json) {
    std::ostringstream j;
    j.precision(6);
    j << "{\"data\": \"" << json_escape(dop.paths.front()) << "\", \"backend\": \"" << json_escape(be.name())
      << "\", \"train_takes\": " << train.takes.size() << ", \"test_takes\": " << test.takes.size()
      << ", \"test_frames\": " << frames.size() << ", \"epochs\": " << o.epochs << ", \"hidden\": " << o.hidden
      << ", \"order\": " << o.order << ", \"seed\": " << o.seed << ", \"styles\": [";
    for (std::size_t s = 0; s < styles; ++s) j << (s ? ", " : "") << "\"" << json_escape(all.styles[s]) << "\"";
    j << "], \"rows\": [";
    const auto list = [&](const std::vector<double>& v) {
      std::ostringstream l;
      l.precision(6);
      l << "[";
      for (std::size_t i = 0; i < v.size(); ++i) l << (i ? ", " : "") << (std::isfinite(v[i]) ? v[i] : -1);
      l << "]";
      return l.str();
    };
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      j << (i ? ", " : "") << "{\"model\": \"" << r.name << "\", \"parameters\": " << r.parameters
        << ", \"train_seconds\": " << r.train_seconds << ", \"mean_field\": " << r.mean_field.all
        << ", \"mean_field_per_style\": " << list(r.mean_field.per_style);
      if (!r.chain.per_style.empty()) j << ", \"chain\": " << r.chain.all << ", \"chain_per_style\": " << list(r.chain.per_style);
      if (r.styled) {
        j << ", \"styles_recognised\": " << r.recognised << ", \"speed_error\": " << r.speed_error
          << ", \"transition_jump\": " << r.transition_jump;
      }
      j << "}";
    }
    j << "]}";
    std::printf("%s\n", j.str().c_str());
    return 0;
  }
  std::printf("\n%s: %zu styles; %zu takes trained on, %zu held out (%zu frames predicted); %d epochs, "
              "H %ld, order %d, CD-%d, seed %llu, on %s\n\n",
              dop.paths.front().c_str(), styles, train.takes.size(), test.takes.size(), frames.size(), o.epochs,
              long(o.hidden), o.order, o.cd, static_cast<unsigned long long>(o.seed), be.name().c_str());
  std::printf("| model | parameters | training | prediction, mean-field | prediction, one chain | styles recognised | speed error | transition jump |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  const auto fixed = [](double v, int decimals) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return std::string(buf);
  };
  for (const Row& r : rows) {
    const std::string params = r.parameters ? std::to_string(r.parameters) : "-";
    const std::string time = r.train_seconds > 0 ? fixed(r.train_seconds, 1) + " s" : "-";
    const std::string chain = r.chain.per_style.empty() ? "-" : fixed(r.chain.all, 3);
    const std::string recognised = r.styled ? std::to_string(r.recognised) + "/" + std::to_string(styles) : "-";
    const std::string speed = r.styled ? std::to_string(std::lround(100 * r.speed_error)) + "%" : "-";
    const std::string jump = r.styled ? fixed(r.transition_jump, 2) : "-";
    std::printf("| %s | %s | %s | %.3f | %s | %s | %s | %s |\n", r.name.c_str(), params.c_str(), time.c_str(),
                r.mean_field.all, chain.c_str(), recognised.c_str(), speed.c_str(), jump.c_str());
  }
  std::printf("\nmean-field prediction error per held-out style:\n\n| model |");
  for (const auto& s : all.styles) std::printf(" %s |", s.c_str());
  std::printf("\n|---|");
  for (std::size_t s = 0; s < styles; ++s) std::printf("---|");
  std::printf("\n");
  for (const Row& r : rows) {
    std::printf("| %s |", r.name.c_str());
    for (double v : r.mean_field.per_style) std::isfinite(v) ? std::printf(" %.3f |", v) : std::printf(" - |");
    std::printf("\n");
  }
  std::printf("\nprediction: mean over held-out frames of the summed squared error of the normalised features;\n"
              "styles recognised: generated clips (%ld frames per style) whose feature means and spreads are\n"
              "nearest their own style's training data; speed error: mean relative gap between a style's\n"
              "generated and real mean joint step; transition jump: largest frame-to-frame joint step of a\n"
              "cross-faded transition (%s -> %s) over the data's largest (<= 1 is smooth).\n",
              long(o.frames), all.styles.front().c_str(), all.styles.back().c_str());
  return 0;
}

}  // namespace

Runner add_compare_command(CLI::App& app, std::string& backend_name) {
  auto o = std::make_shared<CompareOptions>();
  auto dop = std::make_shared<DataOptions>();
  auto* cmd = app.add_subcommand("compare", "Train every model type under one budget on labelled BVH takes and compare them side by side");
  dop->add_to(cmd);
  cmd->add_option("--models", o->models, "Model types to compare (crbm style-crbm gated-crbm factored-crbm fcrbm)")
      ->check(CLI::IsMember({"crbm", "style-crbm", "gated-crbm", "factored-crbm", "fcrbm"}))
      ->delimiter(',');
  cmd->add_option("--epochs", o->epochs, "Epochs for every model (40)")->check(CLI::PositiveNumber);
  cmd->add_option("--hidden", o->hidden, "Hidden units for every model (150)")->check(CLI::PositiveNumber);
  cmd->add_option("--order", o->order, "Frames of history for every model and the AR baseline (12)")->check(CLI::PositiveNumber);
  cmd->add_option("--factors", o->factors, "Factors per interaction of the factored models (60)")->check(CLI::PositiveNumber);
  cmd->add_option("--style-features", o->style_features, "Style features Z of the FCRBM (20)")->check(CLI::PositiveNumber);
  cmd->add_option("--cd", o->cd, "CD-k for every model (10)")->check(CLI::PositiveNumber);
  cmd->add_option("--batch", o->batch, "Minibatch size (50)")->check(CLI::PositiveNumber);
  cmd->add_option("--past-noise", o->past_noise, "Noise stddev on the past in training (0.3)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--init-scale", o->init_scale, "Initial weight scale of the factored models (0.1)")->check(CLI::PositiveNumber);
  cmd->add_option("--frames", o->frames, "Frames generated per style (600)")->check(CLI::Range(std::int64_t(20), std::int64_t(1000000)));
  cmd->add_option("--seed", o->seed, "Seed for every model (1)");
  cmd->add_flag("--json", o->json, "Machine-readable result");
  cmd->add_flag("--quiet", o->quiet, "No progress output");
  cmd->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");
  return [=, &backend_name]() -> int {
    if (!*cmd) return -1;
    if (dop->paths.empty()) throw InvalidArgument("crbm compare needs --data (a folder of labelled BVH takes)");
    return run_compare(*o, *dop, backend_name);
  };
}

}  // namespace crbm::cli
