// Shared pieces of the crbm tool's commands: backend choice, progress display, Ctrl-C, loading
// data, label schedules, checking outputs before long work.
#pragma once

#include <CLI/CLI.hpp>
#include <atomic>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "crbm/backend.hpp"
#include "crbm/files.hpp"
#include "crbm/model_file.hpp"
#include "crbm/motion/dataset.hpp"
#include "crbm/motion/foot_cleanup.hpp"
#include "crbm/motion/training_data.hpp"
#include "crbm/sequence_data.hpp"
#include "crbm/training.hpp"

namespace crbm::cli {

/// Checks for numeric options: CLI11's NonNegativeNumber and PositiveNumber word their refusal
/// as a range up to the largest double (300 digits); these say what the value must be.
extern const CLI::Validator NonNegative;  // a number >= 0
extern const CLI::Validator Positive;     // a number > 0

/// CRBM_BACKEND, or --backend when given, set up by the environment (BackendOptions::from_env).
std::unique_ptr<Backend> make_backend(const std::string& override_name);

/// A device in one line ("platform / name (kind, units, memory)") and as a JSON object.
std::string device_line(const DeviceInfo& d);
std::string device_json(const DeviceInfo& d);

/// Set by SIGINT (Ctrl-C) once install_interrupt_handler() ran.
extern std::atomic<bool> g_interrupted;
void install_interrupt_handler();

/// One line of progress per call on a pipe; a redrawn bar on a terminal.
class Progress {
 public:
  explicit Progress(bool quiet);
  void epoch(const std::string& what, const EpochReport& r);
  /// A line of its own (ends an open progress line first), unless quiet.
  void note(const std::string& line);
  void done();

 private:
  bool tty_;
  bool quiet_;
  bool open_line_ = false;
};

/// Where training or evaluation data comes from.
struct DataOptions {
  std::vector<std::string> paths;  ///< BVH files/folders, or .mat / .csv feature files
  std::string labels_csv;
  std::string pattern;
  std::vector<std::string> given;  ///< "file=style"
  std::string variable;            ///< MAT variable
  double fps = 0;                  ///< resample BVH to this rate (divides theirs)
  void add_to(CLI::App* app);
};

/// "FILE=STYLE" items (--style) as file name -> style; InvalidArgument for a malformed item.
std::map<std::string, std::string> given_styles(const std::vector<std::string>& items);

/// --feature-scale unit|kinematic for the commands that fit a pipeline on BVH takes (train,
/// compare, demo --data); parse_feature_scale turns the choice into the DataSource's.
void add_feature_scale_option(CLI::App* app, std::string* scale);
/// --root-velocity: root or foot (FeaturePipeline's ground velocity).
void add_root_velocity_option(CLI::App* app, std::string* velocity);

/// The data the options name, with the tool's error for a malformed --style FILE=STYLE.
DataSource data_source(const DataOptions& options);

/// Loads data as load_training_data does, with the options' names in its errors.
TrainingData load_data(const DataOptions& options, const FeaturePipeline* pipeline,
                       const std::string& default_variable);

/// The foot clean-up's settings (crbm generate --clean-feet, crbm data clean-feet).
struct CleanFeetOptions {
  FootCleanupOptions settings;
  void add_to(CLI::App* app);
  /// One line: the contacts found and the largest correction per leg.
  static std::string summary(const Motion& motion, const FootCleanupReport& report);
};

}  // namespace crbm::cli
