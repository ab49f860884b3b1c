// Training state in safetensors files: checkpoints, and the state a model file may carry so that
// `crbm train --resume` continues it.
#include <cmath>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/io.hpp"
#include "crbm/text.hpp"

namespace crbm {
namespace {

const std::string* find_meta(const SafetensorsFile& file, const std::string& key) {
  const auto it = file.metadata.find(key);
  return it == file.metadata.end() ? nullptr : &it->second;
}

// `text` read whole by `convert` (std::stoi and the like) into `out`; FormatError otherwise.
template <typename T, typename Convert>
void parse(const std::string& text, const char* key, const char* what, const std::string& source,
           T& out, Convert convert) {
  try {
    std::size_t used = 0;
    out = static_cast<T>(convert(text, &used));
    if (used != text.size()) throw std::invalid_argument(text);
  } catch (const std::exception&) {
    throw FormatError(std::string(key) + " '" + text + "' is not " + what, source, 0);
  }
}

// A comma-separated list of whole numbers under metadata `key` (`what` names it in errors).
std::vector<int> parse_list(const std::string& text, const char* key, const char* what,
                            const std::string& source) {
  std::vector<int> out;
  std::stringstream list(text);
  std::string item;
  while (std::getline(list, item, ',')) {
    int v = 0;
    parse(item, key, what, source, v,
          [](const std::string& t, std::size_t* used) { return std::stoi(t, used); });
    out.push_back(v);
  }
  if (out.empty() || text.back() == ',')
    throw FormatError(std::string(key) + " '" + text + "' is not " + what, source, 0);
  return out;
}

}  // namespace

void put_training_state(SafetensorsFile& file, const TrainingState& state) {
  for (const auto& i : state.increments)
    file.tensors.push_back({"increment." + i.name, i.rows, i.cols, i.values});
  file.metadata["crbm.epoch"] = std::to_string(state.epoch);
  file.metadata["crbm.training.seed"] = std::to_string(state.seed);
  std::ostringstream rate;
  rate.precision(9);  // round-trips a float
  rate << state.learning_rate_scale;
  file.metadata["crbm.training.learning_rate_scale"] = rate.str();
  if (!state.rate_halved_at.empty()) {
    file.metadata["crbm.training.rate_halved_at"] =
        join_list(state.rate_halved_at, ",", [](int e) { return std::to_string(e); });
  }
  if (state.halved_rate_epochs > 0)
    file.metadata["crbm.training.halved_rate_epochs"] = std::to_string(state.halved_rate_epochs);
  if (!state.previous_values.empty()) {
    for (const auto& [prefix, list] : {std::pair{"previous.value.", &state.previous_values},
                                       std::pair{"previous.increment.", &state.previous_increments},
                                       std::pair{"previous.average.", &state.previous_averages}}) {
      for (const auto& i : *list)
        file.tensors.push_back({std::string(prefix) + i.name, i.rows, i.cols, i.values});
    }
    file.metadata["crbm.training.previous_averaged_steps"] =
        std::to_string(state.previous_averaged_steps);
  }
  if (!state.extra_frames.empty()) {  // frame numbers as float32: exact below 2^24
    const auto count = static_cast<std::int64_t>(state.extra_frames.size());
    file.tensors.push_back(
        {"extra.frames", count, 1,
         std::vector<float>(state.extra_frames.begin(), state.extra_frames.end())});
    if (!state.extra_dims.empty()) {
      file.metadata["crbm.training.extra_dims"] =
          join_list(state.extra_dims, ",", [](int d) { return std::to_string(d); });
      file.tensors.push_back({"extra.offsets", count,
                              static_cast<std::int64_t>(state.extra_dims.size()),
                              state.extra_offsets});
    }
  }
  if (state.averaged_steps > 0) {
    for (const auto& a : state.averages)
      file.tensors.push_back({"average." + a.name, a.rows, a.cols, a.values});
    file.metadata["crbm.training.averaged_steps"] = std::to_string(state.averaged_steps);
    file.metadata["crbm.training.average_start"] = std::to_string(state.average_start);
  }
}

TrainingState get_training_state(const SafetensorsFile& file, const std::string& source) {
  TrainingState state;
  const std::string* epoch = find_meta(file, "crbm.epoch");
  if (!epoch) throw FormatError("no crbm.epoch: not a checkpoint", source, 0);
  parse(*epoch, "crbm.epoch", "a number", source, state.epoch,
        [](const std::string& t, std::size_t* used) { return std::stoi(t, used); });
  if (state.epoch < 0) throw FormatError("negative crbm.epoch", source, 0);
  if (const std::string* seed = find_meta(file, "crbm.training.seed")) {
    parse(*seed, "crbm.training.seed", "a whole number", source, state.seed,
          [](const std::string& t, std::size_t* used) { return std::stoull(t, used); });
  }
  // Files without the rate scale were written at scale 1.
  if (const std::string* rate = find_meta(file, "crbm.training.learning_rate_scale")) {
    parse(*rate, "crbm.training.learning_rate_scale", "a number", source, state.learning_rate_scale,
          [](const std::string& t, std::size_t* used) { return std::stof(t, used); });
    if (!(state.learning_rate_scale > 0) || !std::isfinite(state.learning_rate_scale)) {
      throw FormatError("crbm.training.learning_rate_scale must be positive, got " + *rate, source,
                        0);
    }
  }
  // Files without it were written by a run that had not diverged (or before the key existed).
  if (const std::string* halved = find_meta(file, "crbm.training.rate_halved_at")) {
    const char* key = "crbm.training.rate_halved_at";
    state.rate_halved_at = parse_list(*halved, key, "a comma-separated list of epochs", source);
    for (std::size_t k = 0; k < state.rate_halved_at.size(); ++k) {
      const int e = state.rate_halved_at[k];
      if (e < 1 || e > state.epoch || (k > 0 && e < state.rate_halved_at[k - 1]))
        throw FormatError(std::string(key) + " '" + *halved +
                              "' must list epochs from 1 to crbm.epoch (" +
                              std::to_string(state.epoch) + ") in order",
                          source, 0);
    }
  }
  // Files without it were written by a run whose halvings held to its end (or had none).
  if (const std::string* span = find_meta(file, "crbm.training.halved_rate_epochs")) {
    parse(*span, "crbm.training.halved_rate_epochs", "a whole number", source,
          state.halved_rate_epochs,
          [](const std::string& t, std::size_t* used) { return std::stoi(t, used); });
    if (state.halved_rate_epochs < 0)
      throw FormatError("crbm.training.halved_rate_epochs must be 0 or more, got " + *span, source,
                        0);
  }
  // Files without them were written by a run that had not averaged (yet).
  if (const std::string* steps = find_meta(file, "crbm.training.averaged_steps")) {
    parse(*steps, "crbm.training.averaged_steps", "a whole number", source, state.averaged_steps,
          [](const std::string& t, std::size_t* used) { return std::stoll(t, used); });
    if (state.averaged_steps < 0)
      throw FormatError("negative crbm.training.averaged_steps", source, 0);
    const std::string* start = find_meta(file, "crbm.training.average_start");
    if (!start) throw FormatError("crbm.training.averaged_steps without average_start", source, 0);
    parse(*start, "crbm.training.average_start", "a number", source, state.average_start,
          [](const std::string& t, std::size_t* used) { return std::stoi(t, used); });
  }
  if (const std::string* steps = find_meta(file, "crbm.training.previous_averaged_steps")) {
    parse(*steps, "crbm.training.previous_averaged_steps", "a whole number", source,
          state.previous_averaged_steps,
          [](const std::string& t, std::size_t* used) { return std::stoll(t, used); });
    if (state.previous_averaged_steps < 0)
      throw FormatError("negative crbm.training.previous_averaged_steps", source, 0);
  }
  for (const auto& t : file.tensors) {
    if (t.name == "extra.frames") {
      if (t.cols != 1)
        throw FormatError("extra.frames must be one column, got " + std::to_string(t.cols), source,
                          0);
      for (float f : t.data) {
        if (!(f >= 0) || f >= 16777216.0f || f != std::floor(f))
          throw FormatError("extra.frames holds a value that is not a frame number", source, 0);
        state.extra_frames.push_back(static_cast<std::int32_t>(f));
      }
    } else if (t.name == "extra.offsets") {
      state.extra_offsets = t.data;  // its shape is checked against the frames below
    }
  }
  if (const std::string* dims = find_meta(file, "crbm.training.extra_dims")) {
    state.extra_dims = parse_list(*dims, "crbm.training.extra_dims",
                                  "a comma-separated list of dimensions", source);
  }
  if (state.extra_offsets.size() != state.extra_frames.size() * state.extra_dims.size()) {
    throw FormatError(
        "the extra rows' offsets (extra.offsets, " + std::to_string(state.extra_offsets.size()) +
            " values) do not fit " + std::to_string(state.extra_frames.size()) + " frames and " +
            std::to_string(state.extra_dims.size()) + " dimensions (crbm.training.extra_dims)",
        source, 0);
  }
  for (const auto& t : file.tensors) {
    for (const auto& [prefix, list] :
         {std::pair{std::string("increment."), &state.increments},
          std::pair{std::string("average."), &state.averages},
          std::pair{std::string("previous.value."), &state.previous_values},
          std::pair{std::string("previous.increment."), &state.previous_increments},
          std::pair{std::string("previous.average."), &state.previous_averages}}) {
      if (t.name.rfind(prefix, 0) == 0)
        list->push_back({t.name.substr(prefix.size()), t.rows, t.cols, t.data});
    }
  }
  return state;
}

void save_checkpoint(const std::string& path, const Trainer& trainer) {
  SafetensorsFile file = model_to_safetensors(trainer.model());
  file.metadata["crbm.kind"] = "checkpoint";
  put_training_state(file, trainer.state());
  write_safetensors(path, file);
}

void load_checkpoint(const std::string& path, Trainer& trainer) {
  const SafetensorsFile file = read_safetensors(path);
  const std::string* kind = find_meta(file, "crbm.kind");
  if (!kind || *kind != "checkpoint") {
    throw FormatError("not a crbm checkpoint (crbm.kind is not 'checkpoint')", path, 0);
  }
  load_parameters(trainer.model(), file, path);
  const TrainingState state = get_training_state(file, path);
  try {
    trainer.restore(state);
  } catch (const InvalidArgument& e) {
    throw FormatError(e.what(), path, 0);
  }
}

}  // namespace crbm
