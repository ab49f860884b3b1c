// crbm generate: motion from a model file, in a style, a blend, a transition or raw label values.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "commands.hpp"
#include "common.hpp"
#include "crbm/error.hpp"
#include "crbm/files.hpp"
#include "crbm/model_file.hpp"
#include "crbm/motion/viewer.hpp"
#include "crbm/text.hpp"
#include "model_setup.hpp"

namespace crbm::cli {
namespace fs = std::filesystem;
namespace {

struct GenerateOptions {
  std::string model, output, html, features, init;
  std::int64_t frames = 0, streams = 1;
  std::uint64_t seed = 1;
  int gibbs = -1;
  float init_noise = 0;
  bool init_noise_given = false;  // else the model type's default
  bool json = false, prepend = false, clean_feet = false;
  CleanFeetOptions feet;
};

std::string stream_path(const std::string& path, std::int64_t s) {
  if (s == 0) return path;
  const fs::path p(path);
  return (p.parent_path() /
          (p.stem().string() + "-" + std::to_string(s + 1) + p.extension().string()))
      .string();
}

std::string features_csv(const std::vector<float>& features, std::int64_t dim) {
  std::ostringstream out;
  out.precision(7);
  for (std::size_t i = 0; i < features.size(); ++i) {
    out << features[i] << ((static_cast<std::int64_t>(i) + 1) % dim == 0 ? "\n" : ",");
  }
  return out.str();
}

int run_generate(const GenerateOptions& g, const StyleOptions& so,
                 const std::string& backend_name) {
  if (g.frames < 1) throw InvalidArgument("--frames must be >= 1, got " + std::to_string(g.frames));
  if (g.streams < 1) throw InvalidArgument("--streams must be >= 1");
  for (const auto* p : {&g.output, &g.html, &g.features}) {
    if (!p->empty()) check_output_file(*p);
  }
  auto backend = make_backend(backend_name);
  ModelBundle b = load_model_file(*backend, g.model);
  if (!b.has_pipeline && (!g.output.empty() || !g.html.empty())) {
    throw InvalidArgument(g.model +
                          " was trained on feature files (no skeleton): write --features OUT.csv");
  }
  if (g.output.empty() && g.features.empty() && g.html.empty())
    throw InvalidArgument("give -o OUT.bvh, --html or --features");
  SamplerConfig sc = SamplerConfig::for_model(b.type);
  sc.seed = g.seed;
  if (g.gibbs >= 0) sc.gibbs_steps = g.gibbs;
  if (g.init_noise_given) {
    if (!(g.init_noise >= 0) || !std::isfinite(g.init_noise))
      throw InvalidArgument("--init-noise must be finite and >= 0, got " +
                            std::to_string(g.init_noise));
    sc.init_noise = g.init_noise;
  }
  if (g.clean_feet && !b.has_pipeline)
    throw InvalidArgument("--clean-feet needs a model trained on BVH motion (a skeleton)");
  if (g.clean_feet)
    cleanup_legs(b.pipeline.skeleton(),
                 g.feet.settings.ankles);  // the legs exist, before generating
  if (g.prepend && g.init.empty())
    throw InvalidArgument("--prepend needs --init FILE.bvh (the clip to put first)");
  Generator generator = b.generator(g.streams, sc);
  generator.set_schedule(label_schedule(so, b.styles, b.label_dim()));
  ModelBundle::Continuation continued;
  if (g.init.empty()) {
    generator.reseed();  // the seed of the schedule's first style
  } else {
    // Continue the clip: its last frames are the history, and the root goes on from where it
    // stands and the way it faces.
    try {
      continued = b.continuation(read_bvh(g.init));
    } catch (const InvalidArgument& e) {
      throw InvalidArgument("--init " + g.init + ": " + e.what());
    }
    generator.set_history(continued.history);
  }
  const auto features = generator.generate(g.frames);
  const std::vector<float> schedule = generator.schedule().rows(0, g.frames);
  std::vector<ViewerClip> clips;
  std::vector<std::string> cleanups;  // per stream, with --clean-feet
  for (std::int64_t s = 0; s < g.streams; ++s) {
    const auto& f = features[static_cast<std::size_t>(s)];
    if (b.has_pipeline) {
      // With --prepend the clip comes first, then its continuation: one clip.
      MotionStream stream =
          b.motion_stream(continued.origin, g.prepend ? &continued.clip : nullptr);
      stream.push_frames(f);
      // The model's raw output, or that with its planted feet pinned (a separate step).
      FootCleanupReport report;
      const Motion out =
          g.clean_feet ? clean_feet(stream.motion(), g.feet.settings, &report) : stream.motion();
      if (g.clean_feet && !g.json)
        std::printf("stream %ld: %s\n", long(s + 1),
                    CleanFeetOptions::summary(out, report).c_str());
      if (g.clean_feet) cleanups.push_back(foot_cleanup_json(out, report));
      std::vector<float> labels = schedule;
      if (g.prepend && !labels.empty()) {
        labels.insert(labels.begin(),
                      static_cast<std::size_t>(continued.clip.frames * b.label_dim()), 0.0f);
      }
      if (!g.output.empty()) write_bvh(stream_path(g.output, s), out);
      clips.push_back({"stream " + std::to_string(s + 1), out, b.styles, labels});
    }
    if (!g.features.empty())
      write_file_atomically(stream_path(g.features, s), features_csv(f, b.frame_dim()));
  }
  if (!g.html.empty()) write_viewer(g.html, clips, fs::path(g.model).filename().string());
  if (g.json) {
    const std::string clean_up = join_list(cleanups);
    std::printf(
        "{\"frames\": %ld, \"streams\": %ld, \"output\": \"%s\", \"html\": \"%s\", \"features\": "
        "\"%s\"%s%s%s}\n",
        long(g.frames), long(g.streams), json_escape(g.output).c_str(), json_escape(g.html).c_str(),
        json_escape(g.features).c_str(), g.clean_feet ? ", \"clean_up\": [" : "", clean_up.c_str(),
        g.clean_feet ? "]" : "");
  } else {
    std::printf("generated %ld frames x %ld stream(s)", long(g.frames), long(g.streams));
    for (const auto* p : {&g.output, &g.html, &g.features}) {
      if (!p->empty()) std::printf("; wrote %s", p->c_str());
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace

Runner add_generate_command(CLI::App& app, std::string& backend_name) {
  auto go = std::make_shared<GenerateOptions>();
  auto so = std::make_shared<StyleOptions>();
  auto* gen = app.add_subcommand(
      "generate", "Generate motion from a model file, in a style, a blend or a transition");
  gen->add_option("model", go->model, "Model file")->required()->check(CLI::ExistingFile);
  gen->add_option("--frames", go->frames, "Frames to generate")->required();
  so->add_to(gen);
  gen->add_option(
         "--init", go->init,
         "BVH to continue: its last frames seed the history and the root goes on from its end")
      ->check(CLI::ExistingFile);
  gen->add_flag(
      "--prepend", go->prepend,
      "With --init: write the --init clip's frames first, so that the output is one clip");
  gen->add_option("--seed", go->seed, "Seed (1)");
  gen->add_option("--streams", go->streams, "Independent streams generated together (1)");
  gen->add_option("--gibbs", go->gibbs, "Gibbs steps per frame (crbm 30, fcrbm 100)")
      ->check(NonNegative);
  gen->add_option("--init-noise", go->init_noise,
                  "Noise stddev around the previous frame where each frame's chain starts (crbm "
                  "0.01, fcrbm 0.05)")
      ->each([go](const std::string&) { go->init_noise_given = true; });
  gen->add_option("-o,--output", go->output, "BVH to write (more streams: OUT-2.bvh, ...)");
  gen->add_option("--html", go->html, "Viewer page to write");
  gen->add_option("--features", go->features, "CSV of the generated (normalised) features");
  gen->add_flag("--clean-feet", go->clean_feet,
                "Pin the planted feet of the output (crbm data clean-feet; BVH and viewer)");
  go->feet.add_to(gen);
  gen->add_flag("--json", go->json, "Machine-readable result");
  gen->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");
  return [=, &backend_name]() -> int {
    if (!*gen) return -1;
    for (const char* name :
         {"--ankles", "--contact-height", "--contact-speed", "--max-slide", "--contact-blend"}) {
      if (gen->count(name) > 0 && !go->clean_feet)
        throw InvalidArgument(std::string(name) + " sets the clean-up: give --clean-feet too");
    }
    return run_generate(*go, *so, backend_name);
  };
}

}  // namespace crbm::cli
