#include "common.hpp"

#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "crbm/error.hpp"
#include "crbm/registry.hpp"

namespace crbm::cli {

std::atomic<bool> g_interrupted{false};

namespace {
void on_interrupt(int) { g_interrupted = true; }
}  // namespace

void install_interrupt_handler() {
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

namespace {
CLI::Validator number_check(bool zero_allowed) {
  return CLI::Validator(
      [zero_allowed](std::string& text) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(text, v)) return "Value " + text + " is not a number";
        if (v < 0 || (!zero_allowed && v == 0))
          return "Value " + text + (zero_allowed ? " must be 0 or more" : " must be more than 0");
        return {};
      },
      zero_allowed ? "NUMBER >= 0" : "NUMBER > 0", zero_allowed ? "NonNegative" : "Positive");
}
}  // namespace

const CLI::Validator NonNegative = number_check(true);
const CLI::Validator Positive = number_check(false);

std::unique_ptr<Backend> make_backend(const std::string& override_name) {
  return override_name.empty() ? create_backend_from_env()
                               : create_backend(override_name, BackendOptions::from_env());
}

Progress::Progress(bool quiet) : tty_(isatty(STDOUT_FILENO) != 0), quiet_(quiet) {}

void Progress::epoch(const std::string& what, const EpochReport& r) {
  if (r.repeats > 0) {  // a warning, shown even when quiet: the run's rate has changed
    done();
    std::fprintf(stderr, "crbm: warning: %s\n", divergence_warning(what, r).c_str());
  }
  if (quiet_) return;
  const double eta = r.epoch > 0 ? r.elapsed_seconds / r.epoch * (r.epochs - r.epoch) : 0;
  const int m = static_cast<int>(eta) / 60, s = static_cast<int>(eta) % 60;
  if (tty_) {
    const int width = 30, filled = r.epochs ? width * r.epoch / r.epochs : width;
    std::printf("\r%s [%s%s] epoch %d/%d  reconstruction %.4f  ETA %d:%02d ", what.c_str(),
                std::string(static_cast<std::size_t>(filled), '#').c_str(),
                std::string(static_cast<std::size_t>(width - filled), '.').c_str(), r.epoch,
                r.epochs, r.reconstruction_error, m, s);
    std::fflush(stdout);
    open_line_ = true;
  } else {
    const int every = std::max(1, r.epochs / 50);
    if (r.epoch == 1 || r.epoch % every == 0 || r.epoch == r.epochs) {
      std::printf("%s epoch %d/%d reconstruction %.5f |params| %.4g elapsed %.1fs eta %d:%02d\n",
                  what.c_str(), r.epoch, r.epochs, r.reconstruction_error, r.parameter_norm,
                  r.elapsed_seconds, m, s);
      std::fflush(stdout);
    }
  }
}

void Progress::note(const std::string& line) {
  if (quiet_) return;
  done();
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

void Progress::done() {
  if (open_line_) std::printf("\n");
  open_line_ = false;
}

void DataOptions::add_to(CLI::App* app) {
  app->add_option("--data", paths, "BVH files or folders, or .mat / .csv feature files")
      ->required();
  app->add_option("--labels", labels_csv,
                  "labels.csv with columns file,style (default: labels.csv beside the files)");
  app->add_option("--label-pattern", pattern,
                  "Regular expression whose first group in a file name is its style");
  app->add_option("--style", given, "FILE=STYLE, a label given here (repeatable)");
  app->add_option("--variable", variable, "MAT variable holding the sequences");
  app->add_option("--fps", fps, "Resample BVH input to this frame rate (it must divide theirs)");
}

void CleanFeetOptions::add_to(CLI::App* app) {
  auto& o = settings;
  app->add_option("--ankles", o.ankles,
                  "Clean-up: the ankle joint of each leg (default: joints named Foot or Ankle)")
      ->delimiter(',');
  app->add_option("--contact-height", o.height_fraction,
                  "Clean-up: a foot is planted below this fraction of the standing height above "
                  "its floor (0.0075)")
      ->check(Positive);
  app->add_option("--contact-speed", o.speed_fraction,
                  "Clean-up: ... and slower than this many standing heights per second (0.25)")
      ->check(Positive);
  app->add_option("--max-slide", o.max_slide,
                  "Clean-up: hold a foot only within this fraction of the standing height of where "
                  "it was (0.06)")
      ->check(Positive);
  app->add_option("--contact-blend", o.blend,
                  "Clean-up: seconds to fade the correction in and out (0.13)")
      ->check(NonNegative);
}

std::string CleanFeetOptions::summary(const Motion& motion, const FootCleanupReport& report) {
  std::string s = "clean-up: " + std::to_string(report.frames_changed) + " of " +
                  std::to_string(motion.frames) + " frames changed";
  for (const auto& leg : report.legs) {
    char figures[120];
    std::snprintf(figures, sizeof figures,
                  ": %zu contacts, ankle moved %.2f on average, at most %.2f", leg.contacts.size(),
                  leg.mean_correction, leg.largest_correction);
    s += "; " + motion.skeleton.joints[static_cast<std::size_t>(leg.ankle)].name + figures;
    if (leg.unreachable_frames > 0)
      s += " (" + std::to_string(leg.unreachable_frames) + " frames out of reach)";
  }
  return s;
}

std::map<std::string, std::string> given_styles(const std::vector<std::string>& items) {
  std::map<std::string, std::string> out;
  for (const auto& g : items) {
    const auto eq = g.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == g.size()) {
      throw InvalidArgument("--style wants FILE=STYLE, got '" + g + "'");
    }
    out[std::filesystem::path(g.substr(0, eq)).filename().string()] = g.substr(eq + 1);
  }
  return out;
}

DataSource data_source(const DataOptions& o) {
  DataSource d;
  d.paths = o.paths;
  d.labels_csv = o.labels_csv;
  d.pattern = o.pattern;
  d.variable = o.variable;
  d.fps = o.fps;
  d.given = given_styles(o.given);
  return d;
}

void add_feature_scale_option(CLI::App* app, std::string* scale) {
  app->add_option("--feature-scale", *scale,
                  "BVH: each feature at unit variance (unit, the releases') or weighted by how "
                  "far it moves the body's joints (kinematic; docs/motion.md)")
      ->check(CLI::IsMember(
          {feature_scale_name(FeatureScale::kUnit), feature_scale_name(FeatureScale::kKinematic)}));
}

void add_root_velocity_option(CLI::App* app, std::string* velocity) {
  app->add_option("--root-velocity", *velocity,
                  "BVH: the root's ground velocity features measure the root's own move (root, "
                  "the releases') or that of the lowest foot joint (foot; docs/motion.md)")
      ->check(CLI::IsMember(
          {root_velocity_name(RootVelocity::kRoot), root_velocity_name(RootVelocity::kFoot)}));
}

TrainingData load_data(const DataOptions& o, const FeaturePipeline* pipeline,
                       const std::string& default_variable) {
  return load_training_data(data_source(o), pipeline, default_variable);
}

std::string device_line(const DeviceInfo& d) {
  std::string s = d.platform + " / " + d.name + " (" + d.kind;
  if (d.compute_units) s += ", " + std::to_string(d.compute_units) + " compute units";
  if (d.memory_bytes) s += ", " + std::to_string(d.memory_bytes >> 20) + " MiB";
  return s + ")";
}

std::string device_json(const DeviceInfo& d) {
  return "{\"index\": " + std::to_string(d.index) + ", \"name\": \"" + json_escape(d.name) +
         "\", \"platform\": \"" + json_escape(d.platform) + "\", \"kind\": \"" + d.kind +
         "\", \"version\": \"" + json_escape(d.version) +
         "\", \"compute_units\": " + std::to_string(d.compute_units) +
         ", \"memory_bytes\": " + std::to_string(d.memory_bytes) + "}";
}

}  // namespace crbm::cli
