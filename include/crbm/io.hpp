// Model and checkpoint files: safetensors (8-byte little-endian header length, a JSON header,
// raw little-endian float32 data), so Python's safetensors package opens them too. Writes are
// atomic (temp file + rename); reads validate everything and throw FormatError.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "crbm/backend.hpp"
#include "crbm/export.hpp"
#include "crbm/files.hpp"
#include "crbm/model.hpp"
#include "crbm/training.hpp"

namespace crbm {

/// One named float32 tensor on the host (stored as shape [rows, cols]).
struct TensorRecord {
  std::string name;
  std::int64_t rows = 0;
  std::int64_t cols = 0;
  std::vector<float> data;
};

struct CRBM_API SafetensorsFile {
  std::map<std::string, std::string> metadata;  ///< "__metadata__": string to string
  std::vector<TensorRecord> tensors;
  /// The tensor called `name`; FormatError naming `source` when missing.
  const TensorRecord& find(const std::string& name, const std::string& source) const;
};

/// The file's bytes.
CRBM_API std::string serialize_safetensors(const SafetensorsFile& file);
/// Parses and validates a file's bytes (header length, JSON, dtype, shapes, offsets inside the
/// data, no overlaps). `source` names it in errors. Safe on any input (fuzzed).
CRBM_API SafetensorsFile parse_safetensors(const std::string& bytes, const std::string& source);
CRBM_API void write_safetensors(const std::string& path, const SafetensorsFile& file);
CRBM_API SafetensorsFile read_safetensors(const std::string& path);

/// Downloads a tensor into a record.
CRBM_API TensorRecord download_record(Backend& backend, const std::string& name, const Tensor& t);
/// Uploads a record into dst, which must have its shape (FormatError naming source otherwise).
CRBM_API void upload_record(Backend& backend, const TensorRecord& record, const Tensor& dst,
                            const std::string& source);
/// The model's parameters and metadata (crbm.model, crbm.version, crbm.hyper.*).
CRBM_API SafetensorsFile model_to_safetensors(const Model& model);
/// Loads parameter values from a file written for a model of the same type and shapes.
CRBM_API void load_parameters(Model& model, const SafetensorsFile& file, const std::string& source);

/// Adds a training state to a file that holds its model (e.g. a model file written by the command
/// line tool): tensors "increment.<name>", metadata crbm.epoch, crbm.training.seed and
/// crbm.training.learning_rate_scale; once parameter averaging has begun also tensors
/// "average.<name>" and crbm.training.averaged_steps and crbm.training.average_start; after a
/// divergence crbm.training.rate_halved_at, the epochs as a comma-separated list; with divergence
/// repeats the start of the epoch before (TrainingState::previous_values and the rest) as tensors
/// "previous.value.<name>", "previous.increment.<name>", "previous.average.<name>" and
/// crbm.training.previous_averaged_steps.
CRBM_API void put_training_state(SafetensorsFile& file, const TrainingState& state);
/// The training state put_training_state stored; FormatError naming `source` when a key is
/// missing or malformed.
CRBM_API TrainingState get_training_state(const SafetensorsFile& file, const std::string& source);

/// Writes the trainer's model and training state as a checkpoint (crbm.kind = "checkpoint"),
/// atomically.
CRBM_API void save_checkpoint(const std::string& path, const Trainer& trainer);
/// Restores a checkpoint written by save_checkpoint for the same model shape into the trainer's
/// model and state; training then continues exactly as the uninterrupted run would have.
CRBM_API void load_checkpoint(const std::string& path, Trainer& trainer);

}  // namespace crbm
