// crbm train / generate / predict / demo.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "commands.hpp"
#include "common.hpp"
#include "model_setup.hpp"
#include "crbm/crbm.hpp"
#include "crbm/dbn.hpp"
#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"
#include "crbm/fcrbm.hpp"
#include "crbm/generation.hpp"
#include "crbm/io.hpp"
#include "crbm/model_file.hpp"
#include "crbm/motion/synthetic_gait.hpp"
#include "crbm/motion/viewer.hpp"

namespace crbm::cli {
namespace fs = std::filesystem;
namespace {

// A history window per style (from the middle of its first take), so the file alone can seed
// generation.
void add_seeds(ModelBundle& b, const LoadedData& d) {
  const std::int64_t n = b.history_frames(), dim = b.frame_dim();
  const auto take_window = [&](const HostSequence& s) -> std::vector<float> {
    if (s.rows < n) return {};
    const std::int64_t start = std::max<std::int64_t>(0, s.rows / 2 - n);
    return std::vector<float>(s.frames.begin() + start * dim, s.frames.begin() + (start + n) * dim);
  };
  if (d.styles.empty()) {
    for (const auto& s : d.sequences) {
      auto w = take_window(s);
      if (!w.empty()) {
        b.seeds[""] = w;
        break;
      }
    }
    return;
  }
  for (std::size_t i = 0; i < d.dataset.takes.size(); ++i) {
    const std::string& style = d.styles[static_cast<std::size_t>(d.dataset.takes[i].style)];
    if (b.seeds.count(style)) continue;
    auto w = take_window(d.sequences[i]);
    if (!w.empty()) b.seeds[style] = w;
  }
}

// ---- label schedules ---------------------------------------------------------------------------

struct StyleOptions {
  std::string style, blend, transition, values;
  int crossfade = 30;
};

int style_index(const std::vector<std::string>& styles, const std::string& name) {
  for (std::size_t i = 0; i < styles.size(); ++i) {
    if (styles[i] == name) return static_cast<int>(i);
  }
  std::string valid;
  for (const auto& s : styles) valid += (valid.empty() ? "" : ", ") + s;
  throw InvalidArgument("unknown style '" + name + "'; the model's styles are: " + valid);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, sep);) out.push_back(item);
  return out;
}

double number(const std::string& text, const std::string& what) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw InvalidArgument(what + ": '" + text + "' is not a number");
  }
}

// frames x L label weights.
std::vector<float> label_schedule(const StyleOptions& o, const std::vector<std::string>& styles,
                                  std::int64_t labels, std::int64_t frames) {
  const int given = !o.style.empty() + !o.blend.empty() + !o.transition.empty() + !o.values.empty();
  if (given > 1) throw InvalidArgument("give one of --style, --blend, --transition, --style-values");
  std::vector<float> out(static_cast<std::size_t>(frames * labels), 0.0f);
  if (labels == 0) {
    if (given) throw InvalidArgument("this model takes no style labels");
    return out;
  }
  std::vector<float> row(static_cast<std::size_t>(labels), 0.0f);
  const auto fill_all = [&](const std::vector<float>& r) {
    for (std::int64_t f = 0; f < frames; ++f) std::copy(r.begin(), r.end(), out.begin() + f * labels);
  };
  if (!o.values.empty()) {
    const auto items = split(o.values, ',');
    if (static_cast<std::int64_t>(items.size()) != labels) {
      throw InvalidArgument("--style-values needs " + std::to_string(labels) + " comma-separated numbers");
    }
    for (std::size_t i = 0; i < items.size(); ++i) row[i] = static_cast<float>(number(items[i], "--style-values"));
    fill_all(row);
  } else if (!o.blend.empty()) {
    double total = 0;
    for (const auto& item : split(o.blend, ',')) {
      const auto eq = item.find('=');
      if (eq == std::string::npos) throw InvalidArgument("--blend wants NAME=WEIGHT,NAME=WEIGHT, got '" + item + "'");
      const double w = number(item.substr(eq + 1), "--blend weight");
      if (w < 0) throw InvalidArgument("--blend weights must be >= 0");
      row[static_cast<std::size_t>(style_index(styles, item.substr(0, eq)))] += static_cast<float>(w);
      total += w;
    }
    if (!(total > 0)) throw InvalidArgument("--blend weights must not all be 0");
    for (auto& v : row) v = static_cast<float>(v / total);
    fill_all(row);
  } else if (!o.transition.empty()) {
    std::vector<std::pair<std::int64_t, int>> keys;
    for (const auto& item : split(o.transition, ',')) {
      const auto at = item.find('@');
      if (at == std::string::npos) throw InvalidArgument("--transition wants NAME@FRAME,NAME@FRAME, got '" + item + "'");
      const double f = number(item.substr(at + 1), "--transition frame");
      if (f < 0 || f != std::floor(f)) throw InvalidArgument("--transition frames must be whole numbers >= 0");
      keys.push_back({static_cast<std::int64_t>(f), style_index(styles, item.substr(0, at))});
    }
    std::sort(keys.begin(), keys.end());
    for (std::int64_t f = 0; f < frames; ++f) {
      std::size_t k = 0;
      while (k + 1 < keys.size() && keys[k + 1].first <= f) ++k;
      std::fill(row.begin(), row.end(), 0.0f);
      row[static_cast<std::size_t>(keys[k].second)] = 1.0f;
      // Cross-fade over the frames before the next key.
      if (k + 1 < keys.size() && o.crossfade > 0) {
        const std::int64_t start = keys[k + 1].first - o.crossfade;
        if (f >= start) {
          const float a = static_cast<float>(f - start + 1) / static_cast<float>(o.crossfade + 1);
          row[static_cast<std::size_t>(keys[k].second)] = 1 - a;
          row[static_cast<std::size_t>(keys[k + 1].second)] += a;
        }
      }
      std::copy(row.begin(), row.end(), out.begin() + f * labels);
    }
  } else {
    row[static_cast<std::size_t>(o.style.empty() ? 0 : style_index(styles, o.style))] = 1.0f;
    fill_all(row);
  }
  return out;
}

// The seed history for a schedule: the style with most weight at frame 0.
std::vector<float> seed_for(ModelBundle& b, const std::vector<float>& schedule) {
  const std::int64_t l = b.label_dim();
  std::string style;
  if (l > 0 && !b.styles.empty()) {
    std::int64_t best = 0;
    for (std::int64_t i = 1; i < l; ++i) {
      if (schedule[static_cast<std::size_t>(i)] > schedule[static_cast<std::size_t>(best)]) best = i;
    }
    style = b.styles[static_cast<std::size_t>(best)];
  }
  if (auto it = b.seeds.find(style); it != b.seeds.end()) return it->second;
  if (!b.seeds.empty()) return b.seeds.begin()->second;
  return std::vector<float>(static_cast<std::size_t>(b.history_frames() * b.frame_dim()), 0.0f);  // mean pose
}

struct Generated {
  std::vector<std::vector<float>> features;  // per stream: frames x D
  std::vector<float> schedule;               // frames x L
};

Generated run_generation(ModelBundle& b, std::int64_t frames, std::int64_t streams,
                         const std::vector<float>& schedule, const std::vector<float>& history,
                         const SamplerConfig& sc) {
  Backend& be = b.layers().front()->backend();
  Sampler sampler(b.layers(), streams, sc);
  std::vector<float> hist;
  for (std::int64_t s = 0; s < streams; ++s) hist.insert(hist.end(), history.begin(), history.end());
  sampler.set_history(hist);
  const std::int64_t d = b.frame_dim(), l = b.label_dim();
  Tensor labels;
  if (l > 0) {
    std::vector<float> all;
    all.reserve(static_cast<std::size_t>(frames * streams * l));
    for (std::int64_t f = 0; f < frames; ++f)
      for (std::int64_t s = 0; s < streams; ++s)
        all.insert(all.end(), schedule.begin() + f * l, schedule.begin() + (f + 1) * l);
    labels = be.alloc(frames, streams * l);
    be.upload(labels, all.data(), all.size());
  }
  Tensor out = be.alloc(frames, streams * d);
  sampler.generate(frames, labels, out);
  const auto host = be.download(out);
  Generated g;
  g.schedule = schedule;
  g.features.assign(static_cast<std::size_t>(streams), {});
  for (std::int64_t f = 0; f < frames; ++f)
    for (std::int64_t s = 0; s < streams; ++s)
      g.features[static_cast<std::size_t>(s)].insert(g.features[static_cast<std::size_t>(s)].end(),
                                                     host.begin() + (f * streams + s) * d,
                                                     host.begin() + (f * streams + s + 1) * d);
  for (float v : host) {
    if (!std::isfinite(v)) throw Error("generation produced NaN or Inf (the model may be diverged)");
  }
  return g;
}

Motion to_motion(ModelBundle& b, const std::vector<float>& features) {
  const std::int64_t frames = static_cast<std::int64_t>(features.size()) / b.frame_dim();
  const double frame_time = b.pipeline.downsample_factor() * [&] {
    const auto it = b.info.find("frame_time");
    if (it == b.info.end()) return 1.0 / 30;
    try {
      const double t = std::stod(it->second);
      if (t > 0 && t < 10) return t;
    } catch (const std::exception&) {
    }
    throw FormatError("crbm.info.frame_time '" + it->second + "' is not a frame time in seconds", "model file", 0);
  }();
  return b.pipeline.to_motion(b.pipeline.denormalize(features), frames, RootOrigin{}, frame_time);
}

std::string stream_path(const std::string& path, std::int64_t s) {
  if (s == 0) return path;
  const fs::path p(path);
  return (p.parent_path() / (p.stem().string() + "-" + std::to_string(s + 1) + p.extension().string())).string();
}

std::string features_csv(const std::vector<float>& features, std::int64_t dim) {
  std::ostringstream out;
  out.precision(7);
  for (std::size_t i = 0; i < features.size(); ++i) {
    out << features[i] << ((static_cast<std::int64_t>(i) + 1) % dim == 0 ? "\n" : ",");
  }
  return out.str();
}

void save_bundle(const std::string& path, ModelBundle& b, const Trainer* trainer) {
  SafetensorsFile file = bundle_to_safetensors(b);
  if (trainer) {
    file.metadata["crbm.kind"] = "checkpoint";
    trainer->add_state(file);
  }
  write_safetensors(path, file);
}

// ---- train ---------------------------------------------------------------------------------------

int run_train(const ModelOptions& mo, const TrainOptions& to, const DataOptions& dop, const std::string& backend_name) {
  check_output_path(to.output);
  install_interrupt_handler();
  auto backend = make_backend(backend_name);
  Backend& be = *backend;
  const LoadedData data = load_data(dop, nullptr, "train_data");
  ModelBundle bundle;
  SafetensorsFile resume_file;
  if (!to.resume.empty()) {
    resume_file = read_safetensors(to.resume);
    bundle = bundle_from_safetensors(be, resume_file, to.resume);
    if (bundle.type != mo.type) {
      throw InvalidArgument("--resume " + to.resume + " holds a " + bundle.type + ", not a " + mo.type);
    }
  } else {
    bundle = make_bundle(be, mo, data.sequences.front().dim, data.styles.size(), to.seed);
  }
  bundle.styles = data.styles;
  bundle.has_pipeline = data.motion;
  if (data.motion) {
    bundle.pipeline = data.dataset.pipeline;
    bundle.info["frame_time"] = std::to_string(data.dataset.takes.front().motion.frame_time);
  }
  bundle.info["data"] = std::to_string(data.sequences.size()) + " sequences";
  std::vector<HostSequence> sequences = data.sequences;
  if (bundle.label_dim() == 0) {
    for (auto& s : sequences) {  // crbm and cdbn take no labels (styles still pick seeds)
      s.labels.clear();
      s.label_dim = 0;
    }
  }
  const SequenceData device = upload_sequences(be, sequences);
  const TrainingConfig config = training_config(mo.type, to);
  Progress progress(to.quiet || to.json);
  EpochReport last;
  const std::string checkpoint = to.output + ".ckpt";
  if (bundle.dbn) {
    if (!to.resume.empty() || to.checkpoint_every > 0) {
      throw InvalidArgument("--resume and --checkpoint-every are not supported for cdbn (train crbm/fcrbm)");
    }
    bundle.dbn->train(device, config, [&](std::size_t layer, const EpochReport& r) {
      progress.epoch("layer " + std::to_string(layer + 1), r);
      last = r;
      return !g_interrupted;
    });
  } else {
    std::vector<std::int32_t> frames;
    if (!data.styles.empty() && !to.no_balance) frames = data.dataset.balanced_frames(device, bundle.model->order());
    Trainer trainer(*bundle.model, device, config, frames);
    if (!to.resume.empty()) trainer.restore_state(resume_file, to.resume);
    int checkpoint_epoch = 0;
    try {
      last = trainer.run([&](const EpochReport& r) {
        progress.epoch(mo.type, r);
        if (to.checkpoint_every > 0 && r.epoch % to.checkpoint_every == 0) {
          save_bundle(checkpoint, bundle, &trainer);
          checkpoint_epoch = r.epoch;
        }
        return !g_interrupted;
      });
    } catch (const TrainingDiverged& e) {
      progress.done();
      // Checkpoints are written only after an epoch that passed the check, so the last is good.
      const std::string kept = checkpoint_epoch > 0
          ? "; the last checkpoint, " + checkpoint + " (epoch " + std::to_string(checkpoint_epoch) +
                "), is intact with finite parameters, though they may already be on the way up: "
                "train again with a lower --lr-scale, or --resume it with one"
          : (to.resume.empty() ? "; no checkpoint had been written" : "; " + to.resume + " is unchanged");
      throw TrainingDiverged(std::string(e.what()) + "; " + to.output + " was not written" + kept);
    }
    progress.done();
    if (g_interrupted) {
      std::fprintf(stderr, "crbm: interrupted after epoch %d; %s was not written%s\n", trainer.epoch(),
                   to.output.c_str(),
                   to.checkpoint_every > 0 ? ("; the last checkpoint is " + checkpoint).c_str() : "");
      return 130;
    }
  }
  progress.done();
  if (g_interrupted) {
    std::fprintf(stderr, "crbm: interrupted; %s was not written\n", to.output.c_str());
    return 130;
  }
  bundle.info["epochs"] = std::to_string(config.epochs);
  add_seeds(bundle, data);
  save_bundle(to.output, bundle, nullptr);
  if (to.json) {
    std::printf("{\"model\": \"%s\", \"type\": \"%s\", \"epochs\": %d, \"reconstruction_error\": %.6f, "
                "\"seconds\": %.2f, \"backend\": \"%s\"}\n", json_escape(to.output).c_str(), mo.type.c_str(),
                config.epochs, last.reconstruction_error, last.elapsed_seconds, be.name().c_str());
  } else {
    std::printf("wrote %s (%s, %d epochs, reconstruction error %.4f, %.1f s on %s)\n", to.output.c_str(),
                mo.type.c_str(), config.epochs, last.reconstruction_error, last.elapsed_seconds, be.name().c_str());
  }
  return 0;
}

// ---- generate -----------------------------------------------------------------------------------

struct GenerateOptions {
  std::string model, output, html, features, init;
  std::int64_t frames = 0, streams = 1;
  std::uint64_t seed = 1;
  int gibbs = -1;
  bool json = false;
};

int run_generate(const GenerateOptions& g, const StyleOptions& so, const std::string& backend_name) {
  if (g.frames < 1) throw InvalidArgument("--frames must be >= 1, got " + std::to_string(g.frames));
  if (g.streams < 1) throw InvalidArgument("--streams must be >= 1");
  for (const auto* p : {&g.output, &g.html, &g.features}) {
    if (!p->empty()) check_output_path(*p);
  }
  auto backend = make_backend(backend_name);
  ModelBundle b = load_model_file(*backend, g.model);
  if (!b.has_pipeline && (!g.output.empty() || !g.html.empty())) {
    throw InvalidArgument(g.model + " was trained on feature files (no skeleton): write --features OUT.csv");
  }
  if (g.output.empty() && g.features.empty() && g.html.empty()) throw InvalidArgument("give -o OUT.bvh, --html or --features");
  const std::vector<float> schedule = label_schedule(so, b.styles, b.label_dim(), g.frames);
  std::vector<float> history = seed_for(b, schedule);
  if (!g.init.empty()) {
    if (!b.has_pipeline) throw InvalidArgument("--init needs a model trained on BVH motion");
    const Motion init = read_bvh(g.init);
    std::vector<double> raw;
    try {
      raw = b.pipeline.raw_features(init);
    } catch (const InvalidArgument&) {
      throw InvalidArgument("--init " + g.init + " has another skeleton than the model's");
    }
    const auto feats = b.pipeline.normalize(raw);
    const std::int64_t need = b.history_frames() * b.frame_dim();
    if (static_cast<std::int64_t>(feats.size()) < need) {
      throw InvalidArgument("--init " + g.init + " has fewer than the " + std::to_string(b.history_frames()) +
                            " frames of history the model needs");
    }
    history.assign(feats.end() - need, feats.end());
  }
  SamplerConfig sc = SamplerConfig::for_model(b.type);
  sc.seed = g.seed;
  if (g.gibbs >= 0) sc.gibbs_steps = g.gibbs;
  const Generated out = run_generation(b, g.frames, g.streams, schedule, history, sc);
  std::vector<ViewerClip> clips;
  for (std::int64_t s = 0; s < g.streams; ++s) {
    if (b.has_pipeline) {
      const Motion m = to_motion(b, out.features[static_cast<std::size_t>(s)]);
      if (!g.output.empty()) write_bvh(stream_path(g.output, s), m);
      clips.push_back({"stream " + std::to_string(s + 1), m, b.styles, schedule});
    }
    if (!g.features.empty()) {
      write_file_atomically(stream_path(g.features, s), features_csv(out.features[static_cast<std::size_t>(s)], b.frame_dim()));
    }
  }
  if (!g.html.empty()) write_viewer(g.html, clips, fs::path(g.model).filename().string());
  if (g.json) {
    std::printf("{\"frames\": %ld, \"streams\": %ld, \"output\": \"%s\", \"html\": \"%s\", \"features\": \"%s\"}\n",
                long(g.frames), long(g.streams), json_escape(g.output).c_str(), json_escape(g.html).c_str(),
                json_escape(g.features).c_str());
  } else {
    std::printf("generated %ld frames x %ld stream(s)", long(g.frames), long(g.streams));
    for (const auto* p : {&g.output, &g.html, &g.features}) {
      if (!p->empty()) std::printf("; wrote %s", p->c_str());
    }
    std::printf("\n");
  }
  return 0;
}

// ---- predict --------------------------------------------------------------------------------------

struct PredictOptions {
  std::string model;
  std::vector<std::string> ar_data;
  int gibbs = -1, chains = 10;
  bool json = false;
};

int run_predict(const PredictOptions& p, const DataOptions& dop, const std::string& backend_name) {
  auto backend = make_backend(backend_name);
  Backend& be = *backend;
  ModelBundle b = load_model_file(be, p.model);
  const LoadedData data = load_data(dop, b.has_pipeline ? &b.pipeline : nullptr, "test_data");
  if (data.motion != b.has_pipeline) {
    throw InvalidArgument(b.has_pipeline ? "the model was trained on BVH motion: give BVH files"
                                         : "the model was trained on feature files: give .mat or .csv data");
  }
  std::vector<HostSequence> seqs = data.sequences;
  if (seqs.front().dim != b.frame_dim()) {
    throw InvalidArgument("the data has " + std::to_string(seqs.front().dim) + " dims, the model " +
                          std::to_string(b.frame_dim()));
  }
  if (b.label_dim() > 0) {  // map the data's style names onto the model's
    if (data.styles.empty()) throw InvalidArgument("this model needs style labels for the data (--labels, --style, ...)");
    for (std::size_t i = 0; i < seqs.size(); ++i) {
      const int st = style_index(b.styles, data.styles[static_cast<std::size_t>(data.dataset.takes[i].style)]);
      seqs[i].label_dim = b.label_dim();
      seqs[i].labels.assign(static_cast<std::size_t>(seqs[i].rows * b.label_dim()), 0.0f);
      for (std::int64_t f = 0; f < seqs[i].rows; ++f) seqs[i].labels[static_cast<std::size_t>(f * b.label_dim() + st)] = 1.0f;
    }
  } else {
    for (auto& s : seqs) {
      s.labels.clear();
      s.label_dim = 0;
    }
  }
  const SequenceData device = upload_sequences(be, seqs);
  const int n = b.history_frames();
  const auto frames = device.valid_frames(n);
  if (frames.empty()) throw InvalidArgument("no frame of the data has the " + std::to_string(n) + "-frame history the model needs");
  const auto truth = be.download(device.frames);
  const std::int64_t d = device.dim();
  Tensor out = be.alloc(static_cast<std::int64_t>(frames.size()), d);
  SamplerConfig sc = SamplerConfig::for_model(b.type);
  if (p.gibbs >= 0) sc.gibbs_steps = p.gibbs;
  const auto predict = [&](int gibbs, std::uint64_t seed) {
    SamplerConfig c = sc;
    c.gibbs_steps = gibbs;
    c.seed = seed;
    predict_frames(b.layers(), device, frames, c, out);
    return be.download(out);
  };
  std::vector<std::pair<std::string, PredictionScore>> rows;
  rows.push_back({"previous frame", score_predictions(previous_frame_predictions(truth, d, frames), truth, d, frames)});
  // AR(n): fitted on --ar-data (e.g. the training data) when given; else each sequence is
  // predicted by an AR fitted on the other sequences (in-sample only with a single sequence).
  std::vector<float> ar_pred(frames.size() * static_cast<std::size_t>(d));
  std::string ar_name = "AR(" + std::to_string(n) + ") least squares, ";
  if (!p.ar_data.empty()) {
    DataOptions ad;
    ad.paths = p.ar_data;
    const LoadedData train = load_data(ad, b.has_pipeline ? &b.pipeline : nullptr, "train_data");
    ar_pred = AutoregressiveBaseline(train.sequences, n).predict(truth, frames);
    ar_name += "fitted on --ar-data";
  } else if (seqs.size() > 1) {
    for (std::size_t i = 0; i < seqs.size(); ++i) {
      std::vector<HostSequence> others;
      for (std::size_t j = 0; j < seqs.size(); ++j) if (j != i) others.push_back(seqs[j]);
      std::vector<std::int32_t> mine;
      std::vector<std::size_t> where;
      for (std::size_t k = 0; k < frames.size(); ++k) {
        if (frames[k] >= device.starts[i] && frames[k] < device.starts[i] + device.lengths[i]) {
          mine.push_back(frames[k]);
          where.push_back(k);
        }
      }
      if (mine.empty()) continue;
      const auto pr = AutoregressiveBaseline(others, n).predict(truth, mine);
      for (std::size_t k = 0; k < mine.size(); ++k)
        std::copy(pr.begin() + static_cast<std::ptrdiff_t>(k * d), pr.begin() + static_cast<std::ptrdiff_t>((k + 1) * d),
                  ar_pred.begin() + static_cast<std::ptrdiff_t>(where[k] * d));
    }
    ar_name += "leave one sequence out";
  } else {
    ar_pred = AutoregressiveBaseline(seqs, n).predict(truth, frames);
    ar_name += "in-sample (one sequence)";
  }
  rows.push_back({ar_name, score_predictions(ar_pred, truth, d, frames)});
  rows.push_back({b.type + ", one mean-field step", score_predictions(predict(0, 1), truth, d, frames)});
  rows.push_back({b.type + ", one chain of " + std::to_string(sc.gibbs_steps) + " Gibbs steps",
                  score_predictions(predict(sc.gibbs_steps, 1), truth, d, frames)});
  std::vector<float> mean(frames.size() * static_cast<std::size_t>(d), 0.0f);
  for (int c = 0; c < p.chains; ++c) {
    const auto one = predict(sc.gibbs_steps, 100 + static_cast<std::uint64_t>(c));
    for (std::size_t i = 0; i < one.size(); ++i) mean[i] += one[i] / static_cast<float>(p.chains);
  }
  rows.push_back({b.type + ", mean of " + std::to_string(p.chains) + " chains", score_predictions(mean, truth, d, frames)});
  if (b.layers().size() == 1 && b.layers().front()->visible_type() == VisibleType::kGaussian) {
    predict_autoregressive_part(*b.layers().front(), device, frames, out);
    rows.push_back({b.type + ", hiddens off (h = 0): the dynamic biases alone",
                    score_predictions(be.download(out), truth, d, frames)});
  }
  if (p.json) {
    std::printf("{\"frames\": %zu, \"dims\": %ld, \"results\": [", frames.size(), long(d));
    for (std::size_t i = 0; i < rows.size(); ++i) {
      std::printf("%s{\"predictor\": \"%s\", \"mean_sum_squared\": %.6f, \"rms\": %.6f}", i ? ", " : "",
                  json_escape(rows[i].first).c_str(), rows[i].second.mean_sum_squared, rows[i].second.rms);
    }
    std::printf("]}\n");
  } else {
    std::printf("one-step prediction, %zu frames, %ld dims (normalised units)\n", frames.size(), long(d));
    std::printf("  %-56s %12s %10s\n", "predictor", "sum sq/frame", "rms/dim");
    for (const auto& [name, s] : rows) std::printf("  %-56s %12.4f %10.4f\n", name.c_str(), s.mean_sum_squared, s.rms);
  }
  return 0;
}

// ---- demo ---------------------------------------------------------------------------------------

struct DemoOptions {
  std::string data, output = "crbm-demo";
  int epochs = 100;
  std::int64_t frames = 300;
  bool quiet = false;
  bool json = false;
};

int run_demo(const DemoOptions& o, const std::string& backend_name) {
  install_interrupt_handler();
  // The output folder is made only once there is something to put in it, but a folder that
  // cannot be made is reported before any training.
  {
    fs::path existing = fs::absolute(o.output);
    while (!fs::exists(existing) && existing.has_parent_path() && existing != existing.parent_path()) existing = existing.parent_path();
    if (!fs::is_directory(existing) || ::access(existing.c_str(), W_OK) != 0) {
      throw Error("cannot create '" + o.output + "': '" + existing.string() + "' is not a writable folder");
    }
  }
  auto backend = make_backend(backend_name);
  Backend& be = *backend;
  LoadedData data;
  std::string source;
  if (o.data.empty()) {
    data.dataset = synthetic_gait_dataset(3, 400, 1);
    data.motion = true;
    data.styles = data.dataset.styles;
    data.sequences = data.dataset.sequences();
    source = "the built-in synthetic gaits";
  } else {
    DataOptions d;
    d.paths = {o.data};
    data = load_data(d, nullptr, "");
    if (data.styles.empty()) throw InvalidArgument("the demo needs style labels for " + o.data + " (a labels.csv)");
    source = o.data;
  }
  const bool text = !o.json;
  if (text) {
    std::printf("crbm demo on %s backend: %zu takes in %zu styles from %s\n", be.name().c_str(),
                data.dataset.takes.size(), data.styles.size(), source.c_str());
  }
  // The quick preset: a small FCRBM, CD-3, a few minutes at most on two cores.
  ModelOptions mo;
  mo.type = "fcrbm";
  mo.hidden = 150;
  mo.order = 6;
  mo.factors = 60;
  mo.style_features = 20;
  mo.init_scale = 0.1f;
  TrainOptions to;
  to.epochs = o.epochs;
  to.cd = 3;
  to.batch = 50;
  to.lr_scale = 1;  // and the release's unit noise on the past
  ModelBundle b = make_bundle(be, mo, data.sequences.front().dim, data.styles.size(), 1);
  b.styles = data.styles;
  b.has_pipeline = true;
  b.pipeline = data.dataset.pipeline;
  b.info["frame_time"] = std::to_string(data.dataset.takes.front().motion.frame_time);
  const SequenceData device = upload_sequences(be, data.sequences);
  Trainer trainer(*b.model, device, training_config("fcrbm", to), data.dataset.balanced_frames(device, b.model->order()));
  Progress progress(o.quiet || o.json);
  const EpochReport r = trainer.run([&](const EpochReport& e) {
    progress.epoch("training fcrbm", e);
    return !g_interrupted;
  });
  progress.done();
  if (g_interrupted) return 130;
  add_seeds(b, data);
  std::error_code ec;
  fs::create_directories(o.output, ec);
  if (ec) throw Error("cannot create '" + o.output + "': " + ec.message());
  const std::string model_path = (fs::path(o.output) / "demo.crbm").string();
  save_bundle(model_path, b, nullptr);
  if (text) {
    std::printf("trained in %.1f s (reconstruction error %.4f); wrote %s\n", r.elapsed_seconds,
                r.reconstruction_error, model_path.c_str());
  }
  std::vector<ViewerClip> clips;
  std::vector<std::string> written;
  const auto make = [&](const std::string& name, const StyleOptions& so) {
    const auto schedule = label_schedule(so, b.styles, b.label_dim(), o.frames);
    SamplerConfig sc = SamplerConfig::for_model("fcrbm");
    const Generated g = run_generation(b, o.frames, 1, schedule, seed_for(b, schedule), sc);
    const Motion m = to_motion(b, g.features[0]);
    const std::string path = (fs::path(o.output) / (name + ".bvh")).string();
    write_bvh(path, m);
    written.push_back(path);
    clips.push_back({name, m, b.styles, schedule});
  };
  for (const auto& s : b.styles) make(s, StyleOptions{s, "", "", "", 30});
  const std::string a = b.styles[0], c = b.styles[b.styles.size() > 2 ? 2 : b.styles.size() - 1];
  make("blend_" + a + "_" + c, StyleOptions{"", a + "=0.5," + c + "=0.5", "", "", 30});
  make("transition_" + a + "_" + c,
       StyleOptions{"", "", a + "@0," + c + "@" + std::to_string(o.frames / 2), "", 40});
  const std::string html = (fs::path(o.output) / "viewer.html").string();
  write_viewer(html, clips, "crbm demo: " + source);
  if (o.json) {
    std::printf("{\"model\": \"%s\", \"viewer\": \"%s\", \"seconds\": %.2f, \"reconstruction_error\": %.5f, \"bvh\": [",
                json_escape(model_path).c_str(), json_escape(html).c_str(), r.elapsed_seconds, r.reconstruction_error);
    for (std::size_t i = 0; i < written.size(); ++i) std::printf("%s\"%s\"", i ? ", " : "", json_escape(written[i]).c_str());
    std::printf("]}\n");
    return 0;
  }
  std::printf("wrote %zu BVH files (every style, a 50/50 blend, a transition) and the viewer:\n", written.size());
  for (const auto& w : written) std::printf("  %s\n", w.c_str());
  std::printf("open %s in a browser\n", html.c_str());
  return 0;
}

}  // namespace

Runner add_model_commands(CLI::App& app, std::string& backend_name) {
  auto mo = std::make_shared<ModelOptions>();
  auto to = std::make_shared<TrainOptions>();
  auto dop = std::make_shared<DataOptions>();
  auto* train = app.add_subcommand("train", "Train a crbm, fcrbm or cdbn on motion (BVH) or feature files (.mat, .csv)");
  train->add_option("--model", mo->type, kModelTypeList)
      ->required()
      ->check(CLI::IsMember({"crbm", "style-crbm", "gated-crbm", "factored-crbm", "fcrbm", "cdbn"}));
  dop->add_to(train);
  train->add_option("--hidden", mo->hidden, "Hidden units (crbm/cdbn 150, fcrbm 600)")->check(CLI::PositiveNumber);
  train->add_option("--order", mo->order, "Frames of history (crbm/cdbn 3, fcrbm 12)")->check(CLI::PositiveNumber);
  train->add_option("--factors", mo->factors, "fcrbm: factors per interaction (200)")->check(CLI::PositiveNumber);
  train->add_option("--style-features", mo->style_features, "fcrbm: style features Z (100)")->check(CLI::PositiveNumber);
  train->add_option("--sharing", mo->sharing, "fcrbm: none, style, style-past, style-past-visible, full")
      ->check(CLI::IsMember({"none", "style", "style-past", "style-past-visible", "full"}));
  train->add_option("--init-scale", mo->init_scale, "fcrbm: weights start as this times N(0,1) (0.01)");
  train->add_option("--hidden2", mo->hidden2, "cdbn: hidden units of layer 2 (150)")->check(CLI::PositiveNumber);
  train->add_option("--order2", mo->order2, "cdbn: order of layer 2 (3)")->check(CLI::PositiveNumber);
  train->add_option("--max-gated-mib", mo->max_gated_mib, "gated-crbm: refuse three-way weights above this many MiB (256)")->check(CLI::PositiveNumber);
  train->add_option("--epochs", to->epochs, "Epochs (crbm/cdbn 2000, fcrbm 200)")->check(CLI::PositiveNumber);
  train->add_option("--batch", to->batch, "Minibatch size (100)")->check(CLI::PositiveNumber);
  train->add_option("--cd", to->cd, "CD-k steps (crbm 1, fcrbm 10)")->check(CLI::PositiveNumber);
  train->add_option("--lr-scale", to->lr_scale, "Multiply every learning rate by this (1)");
  train->add_option("--past-noise", to->past_noise, "Noise stddev on the past in training (fcrbm 1, crbm 0)");
  train->add_option("--seed", to->seed, "Seed (1)");
  train->add_option("--checkpoint-every", to->checkpoint_every, "Write OUTPUT.ckpt every N epochs")->check(CLI::NonNegativeNumber);
  train->add_option("--resume", to->resume, "Continue from a checkpoint")->check(CLI::ExistingFile);
  train->add_flag("--no-balance", to->no_balance, "Do not repeat takes of rarer styles");
  train->add_flag("--quiet", to->quiet, "No progress output");
  train->add_flag("--json", to->json, "Machine-readable result");
  train->add_option("-o,--output", to->output, "Model file to write")->required();
  train->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");

  auto go = std::make_shared<GenerateOptions>();
  auto so = std::make_shared<StyleOptions>();
  auto* gen = app.add_subcommand("generate", "Generate motion from a model file, in a style, a blend or a transition");
  gen->add_option("model", go->model, "Model file")->required()->check(CLI::ExistingFile);
  gen->add_option("--frames", go->frames, "Frames to generate")->required();
  gen->add_option("--style", so->style, "One style");
  gen->add_option("--blend", so->blend, "NAME=W,NAME=W: a mixture of styles");
  gen->add_option("--transition", so->transition, "NAME@FRAME,NAME@FRAME,...: move from style to style");
  gen->add_option("--crossfade", so->crossfade, "Frames of cross-fade before each transition key (30)")->check(CLI::NonNegativeNumber);
  gen->add_option("--style-values", so->values, "v1,v2,...: raw label values (real-valued controls)");
  gen->add_option("--init", go->init, "BVH whose last frames seed the history")->check(CLI::ExistingFile);
  gen->add_option("--seed", go->seed, "Seed (1)");
  gen->add_option("--streams", go->streams, "Independent streams generated together (1)");
  gen->add_option("--gibbs", go->gibbs, "Gibbs steps per frame (crbm 30, fcrbm 100)")->check(CLI::NonNegativeNumber);
  gen->add_option("-o,--output", go->output, "BVH to write (more streams: OUT-2.bvh, ...)");
  gen->add_option("--html", go->html, "Viewer page to write");
  gen->add_option("--features", go->features, "CSV of the generated (normalised) features");
  gen->add_flag("--json", go->json, "Machine-readable result");
  gen->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");

  auto po = std::make_shared<PredictOptions>();
  auto pdop = std::make_shared<DataOptions>();
  auto* pred = app.add_subcommand("predict", "One-step prediction error beside the previous-frame and AR(n) baselines");
  pred->add_option("model", po->model, "Model file")->required()->check(CLI::ExistingFile);
  pdop->add_to(pred);
  pred->add_option("--ar-data", po->ar_data, "Data to fit the AR(n) baseline on (e.g. the training data)");
  pred->add_option("--gibbs", po->gibbs, "Gibbs steps for the sampled predictions")->check(CLI::NonNegativeNumber);
  pred->add_option("--chains", po->chains, "Chains averaged for the predictive mean (10)")->check(CLI::PositiveNumber);
  pred->add_flag("--json", po->json, "Machine-readable result");
  pred->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");

  auto dm = std::make_shared<DemoOptions>();
  auto* demo = app.add_subcommand("demo", "Train an FCRBM on the built-in gaits (or --data), generate every style, a blend and a transition, and write a viewer");
  demo->add_option("--data", dm->data, "A folder of labelled BVH takes instead of the built-in gaits");
  demo->add_option("-o,--output", dm->output, "Output folder (crbm-demo)");
  demo->add_option("--epochs", dm->epochs, "Training epochs (100)")->check(CLI::PositiveNumber);
  demo->add_option("--frames", dm->frames, "Frames per generated clip (300)")->check(CLI::PositiveNumber);
  demo->add_flag("--quiet", dm->quiet, "No progress bar");
  demo->add_flag("--json", dm->json, "Machine-readable result");
  demo->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");

  return [=, &backend_name]() -> int {
    if (*train) return run_train(*mo, *to, *dop, backend_name);
    if (*gen) return run_generate(*go, *so, backend_name);
    if (*pred) return run_predict(*po, *pdop, backend_name);
    if (*demo) return run_demo(*dm, backend_name);
    return -1;
  };
}

}  // namespace crbm::cli
