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

#include "crbm/conditional_dbn.hpp"
#include "crbm/export.hpp"
#include "crbm/generation.hpp"
#include "crbm/io.hpp"
#include "crbm/model.hpp"
#include "crbm/model_factory.hpp"
#include "crbm/motion/features.hpp"
#include "crbm/motion/motion_stream.hpp"

namespace crbm {

/// The model-file format this crbm writes and reads.
constexpr int kModelFormatVersion = 1;

/// A model file's contents: the model (ModelStack: type, model or DBN) and what generation and
/// evaluation need beside it.
struct CRBM_API ModelBundle : ModelStack {
  bool has_pipeline = false;  ///< false for models trained on feature files
  FeaturePipeline pipeline;
  std::vector<std::string> styles;                  ///< label names (may be empty)
  std::map<std::string, std::vector<float>> seeds;  ///< style (or "") -> history frames x D
  std::map<std::string, std::string> info;          ///< free-form (training data, epochs, ...)
  /// The AR(history_frames()) least-squares fit on the training data, the baseline `crbm
  /// predict` uses by default: (n * D + 1) x D coefficients, row-major, the constant last;
  /// empty when the file has none (files written before it). Stored as tensor "ar.coefficients"
  /// (float32; a trained bundle holds them rounded so, as a loaded one does).
  std::vector<double> ar_coefficients;

  /// Seconds per frame of the model's motion: crbm.info.frame_time (the training takes') times
  /// the pipeline's downsampling; 1/30 s when the file does not say. FormatError for a bad value.
  double frame_time() const;
  /// A generator over this model's layers, style names and seed histories (the bundle must
  /// outlive it).
  Generator generator(std::int64_t streams, const SamplerConfig& config);
  /// A stream that turns this model's generated features into motion, its root path starting at
  /// `origin`. InvalidArgument for a model trained on feature files (no skeleton).
  MotionStream motion_stream(RootOrigin origin = {}, const Motion* prefix = nullptr) const;

  /// What continuing `clip` (BVH motion on this model's skeleton) takes: its last
  /// history_frames() frames as the seed history (Generator::set_history), where the body root
  /// stands for the frame after its last (motion_stream(origin)), and the clip at the model's
  /// frame rate (to prepend). InvalidArgument for another skeleton or too few frames.
  struct Continuation {
    std::vector<float> history;
    RootOrigin origin;
    Motion clip;
  };
  Continuation continuation(const Motion& clip) const;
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
