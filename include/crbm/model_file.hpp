// Model files: everything needed to generate motion from one file. A safetensors file whose
// tensors are the parameters ("W", "Wz", ...; "layer1.W" ... for a conditional DBN) plus seed
// histories per style ("seed.<style>", order x D normalised frames), and whose metadata holds the
// format version, model type, hyperparameters, the feature pipeline (skeleton as BVH text,
// downsampling, kept dimensions, mean, std) and the style names.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "crbm/dbn.hpp"
#include "crbm/export.hpp"
#include "crbm/io.hpp"
#include "crbm/model.hpp"
#include "crbm/motion/features.hpp"

namespace crbm {

/// The model-file format this crbm writes and reads.
constexpr int kModelFormatVersion = 1;
/// The model types a file can hold (ModelBundle::type).
constexpr const char* kModelTypeList = "crbm, style-crbm, gated-crbm, factored-crbm, fcrbm, cdbn";

struct CRBM_API ModelBundle {
  std::string type;                       ///< one of kModelTypeList
  std::unique_ptr<Model> model;           ///< every type but cdbn
  std::unique_ptr<ConditionalDbn> dbn;    ///< cdbn
  bool has_pipeline = false;              ///< false for models trained on feature files
  FeaturePipeline pipeline;
  std::vector<std::string> styles;        ///< label names (may be empty)
  std::map<std::string, std::vector<float>> seeds;  ///< style (or "") -> history frames x D
  std::map<std::string, std::string> info;          ///< free-form (training data, epochs, ...)

  /// The layers as the Sampler takes them.
  std::vector<Model*> layers();
  /// Frames of history generation needs.
  int history_frames();
  /// Feature dimension D of a frame.
  std::int64_t frame_dim();
  std::int64_t label_dim();
};

/// The file's contents as safetensors (parameters downloaded from the device).
CRBM_API SafetensorsFile bundle_to_safetensors(ModelBundle& bundle);
/// Writes a model file atomically.
CRBM_API void save_model_file(const std::string& path, ModelBundle& bundle);
/// Rebuilds the bundle on `backend` from a file's contents, validating format version, type,
/// hyperparameters, pipeline and every tensor. FormatError naming `source` otherwise.
CRBM_API ModelBundle bundle_from_safetensors(Backend& backend, const SafetensorsFile& file,
                                             const std::string& source);
CRBM_API ModelBundle load_model_file(Backend& backend, const std::string& path);

}  // namespace crbm
