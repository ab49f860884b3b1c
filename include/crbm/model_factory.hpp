// Making a model of any type from its name and hyperparameters: the one factory that the command
// line, model-file loading and the C API use, and the value that holds a model of any type.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "crbm/backend.hpp"
#include "crbm/conditional_dbn.hpp"
#include "crbm/export.hpp"
#include "crbm/model.hpp"

namespace crbm {

/// The model types crbm makes, as one line for messages and help texts.
constexpr const char* kModelTypeList = "crbm, style-crbm, gated-crbm, factored-crbm, fcrbm, cdbn";

/// The model types crbm makes (the names in kModelTypeList).
CRBM_API const std::vector<std::string>& model_types();

/// Whether models of `type` take style labels (style-crbm, gated-crbm, fcrbm).
CRBM_API bool model_type_takes_labels(const std::string& type);

/// Hyperparameters as text by name, as Model::hyperparameters() reports them and model files
/// store them. Every type: "visible" (D, required), "seed". crbm, style-crbm, gated-crbm:
/// "hidden", "order", "labels", "gated", "visible_type", "learning_rate",
/// "max_gated_weight_bytes". fcrbm, factored-crbm: "hidden", "order", "labels",
/// "style_features", "factors" ("F" or "Fv,Fa,Fh"), "sharing", "fast_rate", "slow_rate",
/// "init_scale". cdbn: "layers" (2), and per layer i (from 1) "layer<i>.hidden" and
/// "layer<i>.order"; "learning_rate" and "seed" (else layer 1's, "layer1.learning_rate" and
/// "layer1.seed", as files store them); the other CRBM keys of a layer must agree with the stack.
using Hyperparameters = std::map<std::string, std::string>;

/// A model of any type, as the trainer and the sampler take it: one Model, or the layers of a
/// conditional DBN.
struct CRBM_API ModelStack {
  std::string type;                     ///< one of model_types()
  std::unique_ptr<Model> model;         ///< every type but cdbn
  std::unique_ptr<ConditionalDbn> dbn;  ///< cdbn
  /// The layers as the Sampler takes them (bottom first).
  std::vector<Model*> layers();
  /// Frames of history generation needs (the sum of the layers' orders).
  int history_frames();
  /// Feature dimension D of a frame.
  std::int64_t frame_dim();
  /// Labels the top layer takes (0 for the unlabelled types).
  std::int64_t label_dim();
};

/// How strictly make_model reads hyperparameters.
enum class HyperparameterSet {
  kDefaults,  ///< keys left out take the type's defaults (the command line's options)
  kComplete,  ///< every key the type's models report must be there (a model file's)
};

/// A fresh model of `type` on `backend`. InvalidArgument naming the type's valid choices for an
/// unknown type, and the key for a missing, unknown, malformed or out-of-range hyperparameter
/// or one that contradicts the type (e.g. labels for a crbm, "gated" for a style-crbm).
CRBM_API ModelStack make_model(Backend& backend, const std::string& type,
                               const Hyperparameters& hyper,
                               HyperparameterSet set = HyperparameterSet::kDefaults);

}  // namespace crbm
