// crbm demo: train a small FCRBM on the built-in gaits (or --data), generate every style, a blend
// and a transition, and write the BVH files and a viewer page.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <optional>

#include "commands.hpp"
#include "common.hpp"
#include "crbm/error.hpp"
#include "crbm/io.hpp"
#include "crbm/model_file.hpp"
#include "crbm/motion/synthetic_gait.hpp"
#include "crbm/motion/viewer.hpp"
#include "crbm/workflow.hpp"
#include "model_setup.hpp"

namespace crbm::cli {
namespace fs = std::filesystem;
namespace {

struct DemoOptions {
  std::string data, output = "crbm-demo";
  int epochs = 100;
  std::optional<float> past_noise;  // unset: the quick preset's
  int average_epochs = 0;
  std::uint64_t seed = 1;
  std::int64_t frames = 300;
  bool quiet = false;
  bool json = false;
  std::string feature_scale = "unit";
  std::string root_velocity = "root";
};

int run_demo(const DemoOptions& o, const std::string& backend_name) {
  install_interrupt_handler();
  // The output folder is made only once there is something to put in it, but a folder that
  // cannot be made is reported before any training.
  {
    fs::path existing = fs::absolute(o.output);
    while (!fs::exists(existing) && existing.has_parent_path() &&
           existing != existing.parent_path())
      existing = existing.parent_path();
    if (!fs::is_directory(existing) || ::access(existing.c_str(), W_OK) != 0) {
      throw Error("cannot create '" + o.output + "': '" + existing.string() +
                  "' is not a writable folder");
    }
  }
  // The quick preset (a small FCRBM, CD-3, a few minutes at most on two cores) with the options
  // given, checked before any data is read (e.g. --average-epochs past --epochs).
  TrainingRunOptions ro = TrainingRunOptions::quick_fcrbm(o.epochs);
  if (o.past_noise) ro.config.past_noise = *o.past_noise;
  ro.config.average_epochs = o.average_epochs;
  ro.config.seed = o.seed;
  ro.config.validate();
  auto backend = make_backend(backend_name);
  Backend& be = *backend;
  TrainingData data;
  std::string source;
  const FeatureScale scale = parse_feature_scale(o.feature_scale);
  const RootVelocity velocity = parse_root_velocity(o.root_velocity);
  if (o.data.empty()) {
    MotionDataset gaits = synthetic_gait_dataset(3, 400, 1);
    if (scale != FeatureScale::kUnit || velocity != RootVelocity::kRoot)  // fitted again so
      gaits = make_motion_dataset(std::move(gaits.takes), gaits.styles, 1, false, scale, velocity);
    data = TrainingData::from_dataset(std::move(gaits));
    source = "the built-in synthetic gaits";
  } else {
    DataOptions d;
    d.paths = {o.data};
    DataSource from = data_source(d);
    from.feature_scale = scale;
    from.root_velocity = velocity;
    data = load_training_data(from, nullptr, "");
    if (data.styles.empty())
      throw InvalidArgument("the demo needs style labels for " + o.data + " (a labels.csv)");
    source = o.data;
  }
  const bool text = !o.json;
  if (text) {
    std::printf(
        "crbm demo on %s backend: %zu takes in %zu styles from %s (%s feature scale, ground "
        "velocity of the %s)\n",
        be.name().c_str(), data.dataset.takes.size(), data.styles.size(), source.c_str(),
        o.feature_scale.c_str(), o.root_velocity.c_str());
  }
  TrainingRun run(be, data, ro);
  Progress progress(o.quiet || o.json);
  const RunEpoch r = run.run([&](const RunEpoch& e) {
    progress.epoch("training fcrbm", e.report);
    return !g_interrupted;
  });
  progress.done();
  if (g_interrupted) return 130;
  ModelBundle b = run.finish();
  std::error_code ec;
  fs::create_directories(o.output, ec);
  if (ec) throw Error("cannot create '" + o.output + "': " + ec.message());
  const std::string model_path = (fs::path(o.output) / "demo.crbm").string();
  save_model_file(model_path, b);
  if (text) {
    std::printf("trained in %.1f s (reconstruction error %.4f); wrote %s\n",
                r.report.elapsed_seconds, r.report.reconstruction_error, model_path.c_str());
  }
  std::vector<ViewerClip> clips;
  std::vector<std::string> written;
  const auto make = [&](const std::string& name, const StyleOptions& so) {
    Generator generator = b.generator(o.seed, SamplerConfig::for_model("fcrbm"));
    generator.set_schedule(label_schedule(so, b.styles, b.label_dim()));
    generator.reseed();
    MotionStream stream = b.motion_stream();
    stream.push_frames(generator.generate(o.frames)[0]);
    const std::string path = (fs::path(o.output) / (name + ".bvh")).string();
    write_bvh(path, stream.motion());
    written.push_back(path);
    clips.push_back({name, stream.motion(), b.styles, generator.schedule().rows(0, o.frames)});
  };
  for (const auto& s : b.styles) make(s, StyleOptions{s, "", "", "", 30});
  const std::string a = b.styles[0], c = b.styles[b.styles.size() > 2 ? 2 : b.styles.size() - 1];
  make("blend_" + a + "_" + c, StyleOptions{"", a + "=0.5," + c + "=0.5", "", "", 30});
  make("transition_" + a + "_" + c,
       StyleOptions{"", "", a + "@0," + c + "@" + std::to_string(o.frames / 2), "", 40});
  const std::string html = (fs::path(o.output) / "viewer.html").string();
  write_viewer(html, clips, "crbm demo: " + source);
  if (o.json) {
    std::printf(
        "{\"model\": \"%s\", \"viewer\": \"%s\", \"seconds\": %.2f, \"reconstruction_error\": "
        "%.5f, \"feature_scale\": \"%s\", \"root_velocity\": \"%s\", \"past_noise\": %g, "
        "\"average_epochs\": %d, \"seed\": %llu, \"bvh\": [",
        json_escape(model_path).c_str(), json_escape(html).c_str(), r.report.elapsed_seconds,
        r.report.reconstruction_error, o.feature_scale.c_str(), o.root_velocity.c_str(),
        double(ro.config.past_noise), ro.config.average_epochs,
        static_cast<unsigned long long>(ro.config.seed));
    for (std::size_t i = 0; i < written.size(); ++i)
      std::printf("%s\"%s\"", i ? ", " : "", json_escape(written[i]).c_str());
    std::printf("]}\n");
    return 0;
  }
  std::printf("wrote %zu BVH files (every style, a 50/50 blend, a transition) and the viewer:\n",
              written.size());
  for (const auto& w : written) std::printf("  %s\n", w.c_str());
  std::printf("open %s in a browser\n", html.c_str());
  return 0;
}

}  // namespace

Runner add_demo_command(CLI::App& app, std::string& backend_name) {
  auto dm = std::make_shared<DemoOptions>();
  auto* demo = app.add_subcommand("demo",
                                  "Train an FCRBM on the built-in gaits (or --data), generate "
                                  "every style, a blend and a transition, and write a viewer");
  demo->add_option("--data", dm->data,
                   "A folder of labelled BVH takes instead of the built-in gaits");
  add_feature_scale_option(demo, &dm->feature_scale);
  add_root_velocity_option(demo, &dm->root_velocity);
  demo->add_option("-o,--output", dm->output, "Output folder (crbm-demo)");
  demo->add_option("--epochs", dm->epochs, "Training epochs (100)")->check(Positive);
  demo->add_option("--past-noise", dm->past_noise,
                   "Noise stddev on the past in training (1, the quick preset's; the generation "
                   "recipe's 0.45)");  // TrainingConfig::validate checks it
  demo->add_option("--average-epochs", dm->average_epochs,
                   "The model is the mean of the parameters over every step of the last N epochs "
                   "(0: the last step's)");  // TrainingConfig::validate checks it
  demo->add_option("--seed", dm->seed, "Seed of the training and of the generated clips (1)");
  demo->add_option("--frames", dm->frames, "Frames per generated clip (300)")->check(Positive);
  demo->add_flag("--quiet", dm->quiet, "No progress bar");
  demo->add_flag("--json", dm->json, "Machine-readable result");
  demo->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");
  return [=, &backend_name]() -> int { return *demo ? run_demo(*dm, backend_name) : -1; };
}

}  // namespace crbm::cli
