// Real-data check of style modelling: an FCRBM trained on a labelled BVH set (default: the 7
// walking styles of bandai2-walk) generates 600 frames per style and a transition between two
// styles; every generated frame must be finite and move no faster than the data ever does, and
// the transition must never jump further between frames than the data's largest step.
//
//   example_style_check [--data DIR] [--epochs N] [--frames N]
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "crbm/error.hpp"
#include "crbm/factored_conditional_rbm.hpp"
#include "crbm/generation.hpp"
#include "crbm/motion/dataset.hpp"
#include "crbm/motion/kinematics.hpp"
#include "crbm/registry.hpp"
#include "crbm/training.hpp"
#include "shared_data.hpp"

using namespace crbm;

int main(int argc, char** argv) {
  std::string dir = shared_data_dir() + "/bandai2-walk";
  int epochs = 40, cd = 10, gibbs = 100,
      order = 12;  // the release's CD-10 and 12 frames of history
  std::int64_t frames = 600, hidden = 150, factors = 60;
  // The release adds unit-variance noise to the (z-scored) past; on bandai2-walk that let the
  // energetic styles walk up to 27% faster than their data (2 of 4 seeds over the data's largest
  // step). 0.3 kept every style inside on seeds 1-5 (README, "Real-data checks").
  float past_noise = 0.3f;
  std::uint64_t seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc)
      dir = argv[++i];
    else if (a == "--epochs" && i + 1 < argc)
      epochs = std::max(1, std::atoi(argv[++i]));
    else if (a == "--frames" && i + 1 < argc)
      frames = std::max<std::int64_t>(10, std::atoll(argv[++i]));
    else if (a == "--hidden" && i + 1 < argc)
      hidden = std::max<std::int64_t>(1, std::atoll(argv[++i]));
    else if (a == "--factors" && i + 1 < argc)
      factors = std::max<std::int64_t>(1, std::atoll(argv[++i]));
    else if (a == "--order" && i + 1 < argc)
      order = std::max(1, std::atoi(argv[++i]));
    else if (a == "--cd" && i + 1 < argc)
      cd = std::max(1, std::atoi(argv[++i]));
    else if (a == "--gibbs" && i + 1 < argc)
      gibbs = std::max(0, std::atoi(argv[++i]));
    else if (a == "--past-noise" && i + 1 < argc)
      past_noise = std::strtof(argv[++i], nullptr);
    else if (a == "--seed" && i + 1 < argc)
      seed = std::strtoull(argv[++i], nullptr, 10);
    else {
      std::fprintf(stderr,
                   "usage: %s [--data DIR] [--epochs N] [--frames N] [--hidden H] [--factors F] "
                   "[--order N] [--cd K] [--gibbs K] [--past-noise S] [--seed S]\n",
                   argv[0]);
      return 1;
    }
  }
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) {
    std::printf("CRBM_SKIP: %s not found (set CRBM_DATA_DIR or --data)\n", dir.c_str());
    return 0;
  }
  try {
    auto backend = create_backend_from_env();
    Backend& be = *backend;
    const MotionDataset d = load_motion_dataset({dir}, DatasetOptions{});
    if (d.styles.size() < 2) throw InvalidArgument(dir + " needs at least two labelled styles");
    const std::vector<HostSequence> sequences = d.sequences();
    const SequenceData data = upload_sequences(be, sequences);
    FcrbmConfig c;  // the demo's quick preset
    c.visible = d.pipeline.dim();
    c.labels = static_cast<std::int64_t>(d.styles.size());
    c.hidden = hidden;
    c.order = order;
    c.factors = {factors, factors, factors};
    c.style_features = 20;
    c.init_scale = 0.1f;
    c.seed = seed;
    FactoredConditionalRbm model(be, c);
    TrainingConfig t = TrainingConfig::fcrbm_release();
    t.epochs = epochs;
    t.cd_steps = cd;
    t.batch_size = 50;
    t.past_noise = past_noise;
    t.seed = seed;
    Trainer trainer(model, data, t, d.balanced_frames(sequences, c.order));
    const EpochReport r = trainer.run();
    std::printf(
        "%s: %zu takes, %zu styles, %ld feature dims; FCRBM trained %d epochs in %.1f s "
        "(reconstruction %.3f) on %s\n",
        dir.c_str(), d.takes.size(), d.styles.size(), long(c.visible), epochs, r.elapsed_seconds,
        r.reconstruction_error, be.name().c_str());
    // The data's own largest joint step.
    const int root = d.pipeline.body_root();
    double data_max = 0, data_mean = 0;
    std::vector<double> style_max(d.styles.size(), 0.0), style_mean(d.styles.size(), 0.0);
    std::vector<std::size_t> style_count(d.styles.size(), 0);
    std::size_t count = 0;
    for (const auto& take : d.takes) {
      for (double s :
           largest_joint_steps(downsample(take.motion, d.pipeline.downsample_factor()), root)) {
        data_max = std::max(data_max, s);
        style_max[static_cast<std::size_t>(take.style)] =
            std::max(style_max[static_cast<std::size_t>(take.style)], s);
        data_mean += s;
        style_mean[static_cast<std::size_t>(take.style)] += s;
        ++style_count[static_cast<std::size_t>(take.style)];
        ++count;
      }
    }
    data_mean /= double(count);
    for (std::size_t s = 0; s < style_mean.size(); ++s)
      style_mean[s] /= double(std::max<std::size_t>(1, style_count[s]));
    const auto all = be.download(data.frames);
    const auto generate = [&](const std::vector<float>& schedule, std::size_t seed_take) {
      SamplerConfig sc = SamplerConfig::for_model("fcrbm");
      sc.gibbs_steps = gibbs;
      Sampler sampler(model, 1, sc);
      const std::int64_t start = data.starts[seed_take] + data.lengths[seed_take] / 2;
      sampler.set_history(std::vector<float>(all.begin() + start * c.visible,
                                             all.begin() + (start + c.order) * c.visible));
      Tensor labels = be.alloc(frames, c.labels), out = be.alloc(frames, c.visible);
      be.upload(labels, schedule.data(), schedule.size());
      sampler.generate(frames, labels, out);
      const auto feats = be.download(out);
      for (float v : feats) {
        if (!std::isfinite(v)) throw Error("generated NaN or Inf");
      }
      return d.pipeline.to_motion(
          d.pipeline.denormalize(feats), frames, RootOrigin{},
          d.takes.front().motion.frame_time * d.pipeline.downsample_factor());
    };
    bool ok = true;
    std::printf("\n  %-12s %22s %22s %10s  (all data: mean %.3f, largest %.3f)\n", "style",
                "mean step (data)", "largest step (data)", "p99", data_mean, data_max);
    for (std::size_t s = 0; s < d.styles.size(); ++s) {
      std::vector<float> schedule(static_cast<std::size_t>(frames * c.labels), 0.0f);
      for (std::int64_t f = 0; f < frames; ++f)
        schedule[static_cast<std::size_t>(f * c.labels) + s] = 1.0f;
      std::size_t take = 0;
      while (d.takes[take].style != static_cast<int>(s)) ++take;
      const auto steps = largest_joint_steps(generate(schedule, take), root);
      const double mx = *std::max_element(steps.begin(), steps.end());
      double mean = 0;
      for (double v : steps) mean += v / double(steps.size());
      auto sorted = steps;
      std::sort(sorted.begin(), sorted.end());
      const double p99 = sorted[sorted.size() * 99 / 100];
      const bool good = mx <= data_max;
      ok = ok && good;
      std::printf("  %-12s %10.3f (%9.3f) %10.3f (%9.3f) %10.3f  %s\n", d.styles[s].c_str(), mean,
                  style_mean[s], mx, style_max[s], p99, good ? "ok" : "FASTER THAN THE DATA");
    }
    // A transition from the first style to the last, cross-faded over 60 frames at mid-clip.
    std::vector<float> schedule(static_cast<std::size_t>(frames * c.labels), 0.0f);
    const std::int64_t mid = frames / 2, fade = 60;
    for (std::int64_t f = 0; f < frames; ++f) {
      const float a = std::clamp(float(f - (mid - fade)) / float(fade), 0.0f, 1.0f);
      schedule[static_cast<std::size_t>(f * c.labels)] = 1 - a;
      schedule[static_cast<std::size_t>(f * c.labels + c.labels - 1)] += a;
    }
    const auto steps = largest_joint_steps(generate(schedule, 0), root);
    const double mx = *std::max_element(steps.begin(), steps.end());
    const bool smooth = mx <= data_max;
    ok = ok && smooth;
    std::printf(
        "  transition %s -> %s: largest frame-to-frame joint step %.3f (data's largest %.3f): %s\n",
        d.styles.front().c_str(), d.styles.back().c_str(), mx, data_max,
        smooth ? "smooth" : "JUMPS");
    return ok ? 0 : 3;
  } catch (const Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
