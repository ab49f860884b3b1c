// crbm compare: every model type trained under one budget on one labelled BVH set, side by side:
// size, training time, one-step prediction on held-out takes (per style and overall) beside the
// previous-frame and AR(n) baselines, and for the style-aware models how well generated styles
// can be told apart and how smoothly a transition moves.
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "commands.hpp"
#include "common.hpp"
#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"

namespace crbm::cli {
namespace {

struct CompareOptions : ComparisonConfig {
  bool json = false;
  bool quiet = false;
  std::string feature_scale = "unit";
  std::string root_velocity = "root";
};

int run_compare(const CompareOptions& o, const DataOptions& dop, const std::string& backend_name) {
  install_interrupt_handler();
  auto backend = make_backend(backend_name);
  Backend& be = *backend;
  DataSource source = data_source(dop);
  source.feature_scale = parse_feature_scale(o.feature_scale);
  source.root_velocity = parse_root_velocity(o.root_velocity);
  const TrainingData loaded = load_training_data(source, nullptr, "");
  if (!loaded.motion || loaded.styles.size() < 2) {
    throw InvalidArgument(
        "crbm compare needs BVH takes labelled with at least two styles (--labels, "
        "--label-pattern, --style)");
  }
  const MotionDataset& all = loaded.dataset;
  const std::size_t styles = all.styles.size();
  Progress progress(o.quiet || o.json);
  const ComparisonReport report =
      compare_models(be, all, o, [&](const std::string& type, const EpochReport& r) {
        progress.epoch(type, r);
        if (r.epoch == r.epochs) progress.done();
        return !g_interrupted;
      });
  progress.done();
  if (report.interrupted) return 130;
  const auto& rows = report.rows;
  const std::size_t train_takes = report.train_takes, test_takes = report.test_takes;
  const std::size_t predicted = report.test_frames;

  if (o.json) {
    std::ostringstream j;
    j.precision(6);
    j << "{\"data\": \"" << json_escape(dop.paths.front()) << "\", \"backend\": \""
      << json_escape(be.name()) << "\", \"train_takes\": " << train_takes
      << ", \"test_takes\": " << test_takes << ", \"test_frames\": " << predicted
      << ", \"epochs\": " << o.epochs << ", \"average_epochs\": " << o.average_epochs
      << ", \"hidden\": " << o.hidden << ", \"order\": " << o.order << ", \"feature_scale\": \""
      << o.feature_scale << "\", \"root_velocity\": \"" << o.root_velocity
      << "\", \"seed\": " << o.seed << ", \"styles\": [";
    for (std::size_t s = 0; s < styles; ++s)
      j << (s ? ", " : "") << "\"" << json_escape(all.styles[s]) << "\"";
    j << "], \"rows\": [";
    const auto list = [&](const std::vector<double>& v) {
      std::ostringstream l;
      l.precision(6);
      l << "[";
      for (std::size_t i = 0; i < v.size(); ++i)
        l << (i ? ", " : "") << (std::isfinite(v[i]) ? v[i] : -1);
      l << "]";
      return l.str();
    };
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const ComparisonRow& r = rows[i];
      j << (i ? ", " : "") << "{\"model\": \"" << r.name << "\", \"parameters\": " << r.parameters
        << ", \"train_seconds\": " << r.train_seconds << ", \"mean_field\": " << r.mean_field.all
        << ", \"mean_field_per_style\": " << list(r.mean_field.per_style);
      if (!r.chain.per_style.empty())
        j << ", \"chain\": " << r.chain.all << ", \"chain_per_style\": " << list(r.chain.per_style);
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
  const std::string averaged = o.average_epochs > 0 ? " (parameters averaged over the last " +
                                                          std::to_string(o.average_epochs) + ")"
                                                    : "";
  std::printf(
      "\n%s: %zu styles; %zu takes trained on, %zu held out (%zu frames predicted); %d epochs%s, "
      "H %ld, order %d, CD-%d, %s feature scale, ground velocity of the %s, seed %llu, on %s\n\n",
      dop.paths.front().c_str(), styles, train_takes, test_takes, predicted, o.epochs,
      averaged.c_str(), long(o.hidden), o.order, o.cd, o.feature_scale.c_str(),
      o.root_velocity.c_str(), static_cast<unsigned long long>(o.seed), be.name().c_str());
  std::printf(
      "| model | parameters | training | prediction, mean-field | prediction, one chain | styles "
      "recognised | speed error | transition jump |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  const auto fixed = [](double v, int decimals) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return std::string(buf);
  };
  for (const ComparisonRow& r : rows) {
    const std::string params = r.parameters ? std::to_string(r.parameters) : "-";
    const std::string time = r.train_seconds > 0 ? fixed(r.train_seconds, 1) + " s" : "-";
    const std::string chain = r.chain.per_style.empty() ? "-" : fixed(r.chain.all, 3);
    const std::string recognised =
        r.styled ? std::to_string(r.recognised) + "/" + std::to_string(styles) : "-";
    const std::string speed =
        r.styled ? std::to_string(std::lround(100 * r.speed_error)) + "%" : "-";
    const std::string jump = r.styled ? fixed(r.transition_jump, 2) : "-";
    std::printf("| %s | %s | %s | %.3f | %s | %s | %s | %s |\n", r.name.c_str(), params.c_str(),
                time.c_str(), r.mean_field.all, chain.c_str(), recognised.c_str(), speed.c_str(),
                jump.c_str());
  }
  std::printf("\nmean-field prediction error per held-out style:\n\n| model |");
  for (const auto& s : all.styles) std::printf(" %s |", s.c_str());
  std::printf("\n|---|");
  for (std::size_t s = 0; s < styles; ++s) std::printf("---|");
  std::printf("\n");
  for (const ComparisonRow& r : rows) {
    std::printf("| %s |", r.name.c_str());
    for (double v : r.mean_field.per_style)
      std::isfinite(v) ? std::printf(" %.3f |", v) : std::printf(" - |");
    std::printf("\n");
  }
  std::printf(
      "\nprediction: mean over held-out frames of the summed squared error of the normalised "
      "features;\n"
      "styles recognised: generated clips (%ld frames per style) that a linear classifier of pose "
      "and\n"
      "speed statistics, fitted on the training takes, calls their own style; speed error: mean "
      "relative\n"
      "gap between a style's generated and real horizontal root speed; transition jump: largest\n"
      "frame-to-frame joint step of a cross-faded transition (%s -> %s) over the data's largest "
      "(<= 1\n"
      "is smooth). docs/evaluation.md defines each measure.\n",
      long(o.frames), all.styles.front().c_str(), all.styles.back().c_str());
  return 0;
}

}  // namespace

Runner add_compare_command(CLI::App& app, std::string& backend_name) {
  auto o = std::make_shared<CompareOptions>();
  auto dop = std::make_shared<DataOptions>();
  auto* cmd = app.add_subcommand("compare",
                                 "Train every model type under one budget on labelled BVH takes "
                                 "and compare them side by side");
  dop->add_to(cmd);
  cmd->add_option("--models", o->models,
                  "Model types to compare (crbm style-crbm gated-crbm factored-crbm fcrbm)")
      ->check(CLI::IsMember({"crbm", "style-crbm", "gated-crbm", "factored-crbm", "fcrbm"}))
      ->delimiter(',');
  cmd->add_option("--epochs", o->epochs, "Epochs for every model (40)")->check(Positive);
  cmd->add_option("--hidden", o->hidden, "Hidden units for every model (150)")->check(Positive);
  cmd->add_option("--order", o->order, "Frames of history for every model and the AR baseline (12)")
      ->check(Positive);
  cmd->add_option("--factors", o->factors, "Factors per interaction of the factored models (60)")
      ->check(Positive);
  cmd->add_option("--style-features", o->style_features, "Style features Z of the FCRBM (20)")
      ->check(Positive);
  cmd->add_option("--cd", o->cd, "CD-k for every model (10)")->check(Positive);
  cmd->add_option("--batch", o->batch, "Minibatch size (50)")->check(Positive);
  cmd->add_option("--past-noise", o->past_noise, "Noise stddev on the past in training (0.3)")
      ->check(NonNegative);
  cmd->add_option("--average-epochs", o->average_epochs,
                  "Each model is the mean of its parameters over every step of the last N epochs "
                  "(0: the last step's)")
      ->check(NonNegative);
  cmd->add_option("--init-scale", o->init_scale,
                  "Initial weight scale of the factored models (0.1)")
      ->check(Positive);
  cmd->add_option("--frames", o->frames, "Frames generated per style (600)")
      ->check(CLI::Range(std::int64_t(20), std::int64_t(1000000)));
  add_feature_scale_option(cmd, &o->feature_scale);
  add_root_velocity_option(cmd, &o->root_velocity);
  cmd->add_option("--seed", o->seed, "Seed for every model (1)");
  cmd->add_flag("--json", o->json, "Machine-readable result");
  cmd->add_flag("--quiet", o->quiet, "No progress output");
  cmd->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");
  return [=, &backend_name]() -> int {
    if (!*cmd) return -1;
    if (dop->paths.empty())
      throw InvalidArgument("crbm compare needs --data (a folder of labelled BVH takes)");
    return run_compare(*o, *dop, backend_name);
  };
}

}  // namespace crbm::cli
