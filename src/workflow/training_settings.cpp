// Training settings by name, as text: what the C API's settings string and the Python module's
// keywords set (include/crbm/workflow.hpp, set_training_setting).
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>

#include "crbm/error.hpp"
#include "crbm/text.hpp"
#include "crbm/workflow.hpp"

namespace crbm {
namespace {

[[noreturn]] void bad_value(const std::string& name, const std::string& value,
                            const std::string& want) {
  throw InvalidArgument("training setting '" + name + "': '" + value + "' is not " + want);
}

long long integer(const std::string& name, const std::string& value) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(value.c_str(), &end, 10);
  if (value.empty() || *end != '\0' || errno == ERANGE) bad_value(name, value, "an integer");
  return v;
}

int small_integer(const std::string& name, const std::string& value) {
  const long long v = integer(name, value);
  if (v < -2147483647LL || v > 2147483647LL) bad_value(name, value, "an integer of 32 bits");
  return static_cast<int>(v);
}

double real(const std::string& name, const std::string& value) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    bad_value(name, value, "a finite number");
  return v;
}

bool flag(const std::string& name, const std::string& value) {
  if (value == "1" || value == "true" || value == "True" || value == "yes") return true;
  if (value == "0" || value == "false" || value == "False" || value == "no") return false;
  bad_value(name, value, "a bool (1, true, yes; 0, false, no)");
}

// A setting's parser, given its name (for messages) and its value.
template <class Target>
using Setter = std::function<void(Target&, const std::string& name, const std::string& value)>;

const std::map<std::string, Setter<TrainingRunOptions>>& run_setters() {
  // The key is the setting's name; where a check needs the whole configuration (e.g. average
  // epochs against epochs), TrainingConfig::validate and TrainingRun make it.
  static const std::map<std::string, Setter<TrainingRunOptions>> table = {
      // TrainingConfig
      {"epochs", [](auto& o, auto& n, auto& v) { o.config.epochs = small_integer(n, v); }},
      {"batch_size", [](auto& o, auto& n, auto& v) { o.config.batch_size = integer(n, v); }},
      {"cd_steps", [](auto& o, auto& n, auto& v) { o.config.cd_steps = small_integer(n, v); }},
      {"weight_decay",
       [](auto& o, auto& n, auto& v) { o.config.weight_decay = float(real(n, v)); }},
      {"momentum", [](auto& o, auto& n, auto& v) { o.config.momentum = float(real(n, v)); }},
      {"momentum_delay",
       [](auto& o, auto& n, auto& v) { o.config.momentum_delay = small_integer(n, v); }},
      {"past_noise", [](auto& o, auto& n, auto& v) { o.config.past_noise = float(real(n, v)); }},
      {"learning_rate_scale",
       [](auto& o, auto& n, auto& v) { o.config.learning_rate_scale = float(real(n, v)); }},
      {"rate_decay_epochs",
       [](auto& o, auto& n, auto& v) { o.config.rate_decay_epochs = small_integer(n, v); }},
      {"final_rate_fraction",
       [](auto& o, auto& n, auto& v) { o.config.final_rate_fraction = float(real(n, v)); }},
      {"average_epochs",
       [](auto& o, auto& n, auto& v) { o.config.average_epochs = small_integer(n, v); }},
      {"divergence_retries",
       [](auto& o, auto& n, auto& v) { o.config.divergence_retries = small_integer(n, v); }},
      {"halved_rate_epochs",
       [](auto& o, auto& n, auto& v) { o.config.halved_rate_epochs = small_integer(n, v); }},
      {"chain_start", [](auto& o, auto&, auto& v) { o.config.chain_start = parse_chain_start(v); }},
      {"seed",
       [](auto& o, auto& n, auto& v) {
         errno = 0;
         char* end = nullptr;
         const unsigned long long s = std::strtoull(v.c_str(), &end, 10);
         if (v.empty() || v[0] < '0' || v[0] > '9' || *end != '\0' || errno == ERANGE)
           bad_value(n, v, "a seed (a whole number from 0 to 2^64 - 1)");
         o.config.seed = static_cast<std::uint64_t>(s);
       }},
      // TrainingRunOptions
      {"balance", [](auto& o, auto& n, auto& v) { o.balance = flag(n, v); }},
      {"blend_takes", [](auto& o, auto& n, auto& v) { o.blend_takes = flag(n, v); }},
      {"ar_init",
       [](auto& o, auto& n, auto& v) {
         if (v != "random" && v != "least-squares") bad_value(n, v, "random or least-squares");
         o.ar_init_least_squares = v == "least-squares";
       }},
      {"root_past_noise", [](auto& o, auto& n, auto& v) { o.root_past_noise = float(real(n, v)); }},
      {"root_level_noise",
       [](auto& o, auto& n, auto& v) { o.root_level_noise = float(real(n, v)); }},
      {"rollout_levels",
       [](auto& o, auto& n, auto& v) { o.rollout_levels.frames = small_integer(n, v); }},
      {"rollout_fraction",
       [](auto& o, auto& n, auto& v) { o.rollout_levels.fraction = real(n, v); }},
      {"rollout_every",
       [](auto& o, auto& n, auto& v) { o.rollout_levels.every = small_integer(n, v); }},
      {"resume", [](auto& o, auto&, auto& v) { o.resume = v; }},
      {"checkpoint", [](auto& o, auto&, auto& v) { o.checkpoint = v; }},
      {"checkpoint_every",
       [](auto& o, auto& n, auto& v) { o.checkpoint_every = small_integer(n, v); }},
      {"validate_every", [](auto& o, auto& n, auto& v) { o.validate_every = small_integer(n, v); }},
      {"early_stop", [](auto& o, auto& n, auto& v) { o.early_stop = flag(n, v); }},
      {"patience", [](auto& o, auto& n, auto& v) { o.patience = small_integer(n, v); }},
  };
  return table;
}

const std::map<std::string, Setter<DataSource>>& data_setters() {
  static const std::map<std::string, Setter<DataSource>> table = {
      {"feature_scale", [](auto& d, auto&, auto& v) { d.feature_scale = parse_feature_scale(v); }},
      {"root_velocity", [](auto& d, auto&, auto& v) { d.root_velocity = parse_root_velocity(v); }},
      {"root_children",
       [](auto& d, auto& n, auto& v) {
         if (v != "local" && v != "heading") bad_value(n, v, "local or heading");
         d.children_in_heading_frame = v == "heading";
       }},
      {"smooth_data", [](auto& d, auto& n, auto& v) { d.smooth_seconds = real(n, v); }},
      {"labels_csv", [](auto& d, auto&, auto& v) { d.labels_csv = v; }},
      {"label_pattern", [](auto& d, auto&, auto& v) { d.pattern = v; }},
      {"fps", [](auto& d, auto& n, auto& v) { d.fps = real(n, v); }},
      {"variable", [](auto& d, auto&, auto& v) { d.variable = v; }},
  };
  return table;
}

}  // namespace

std::vector<std::string> training_setting_names(bool with_data) {
  std::vector<std::string> names;
  for (const auto& entry : run_setters()) names.push_back(entry.first);
  if (with_data)
    for (const auto& entry : data_setters()) names.push_back(entry.first);
  std::sort(names.begin(), names.end());
  return names;
}

void set_data_setting(DataSource& source, const std::string& name, const std::string& value) {
  const auto data = data_setters().find(name);
  if (data == data_setters().end()) {
    throw InvalidArgument("'" + name + "' is not a data setting; they are: " +
                          join_list(data_setters(), ", ", [](const auto& e) { return e.first; }));
  }
  data->second(source, name, value);
}

void set_training_setting(TrainingRunOptions& options, const std::string& name,
                          const std::string& value, DataSource* source) {
  if (const auto run = run_setters().find(name); run != run_setters().end()) {
    run->second(options, name, value);
  } else if (const auto data = data_setters().find(name); data != data_setters().end()) {
    if (!source) {
      throw InvalidArgument("training setting '" + name +
                            "' is a data setting: it is set where the data is loaded");
    }
    data->second(*source, name, value);
  } else {
    if (name.empty()) throw InvalidArgument("a training setting needs a name");
    options.hyperparameters[name] = value;  // make_model checks it, naming the type's
  }
}

}  // namespace crbm
