#include "crbm/model_file.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "crbm/conditional_rbm.hpp"
#include "crbm/error.hpp"
#include "crbm/factored_conditional_rbm.hpp"
#include "crbm/io.hpp"
#include "crbm/text.hpp"
#include "crbm/version.hpp"

namespace crbm {
namespace {

const std::string& meta(const SafetensorsFile& f, const std::string& key,
                        const std::string& source) {
  const auto it = f.metadata.find(key);
  if (it == f.metadata.end()) throw FormatError("missing metadata '" + key + "'", source, 0);
  return it->second;
}

void put_model(SafetensorsFile& out, const Model& m, const std::string& prefix) {
  for (const auto& [k, v] : m.hyperparameters()) out.metadata["crbm." + prefix + "hyper." + k] = v;
  for (const auto& p : m.parameters()) {
    out.tensors.push_back(download_record(m.backend(), prefix + p.name, p.value));
    if (!p.shared_as.empty()) out.metadata["crbm." + prefix + "shared." + p.name] = p.shared_as;
  }
}

void get_parameters(Model& m, const SafetensorsFile& f, const std::string& prefix,
                    const std::string& source) {
  for (auto& p : m.parameters())
    upload_record(m.backend(), f.find(prefix + p.name, source), p.value, source);
}

// The hyperparameters stored under crbm.<prefix>hyper.*.
Hyperparameters hyperparameters_of(const SafetensorsFile& f, const std::string& prefix) {
  Hyperparameters h;
  const std::string key = "crbm." + prefix + "hyper.";
  for (const auto& [k, v] : f.metadata) {
    if (k.rfind(key, 0) == 0) h[prefix + k.substr(key.size())] = v;
  }
  return h;
}

}  // namespace

double ModelBundle::frame_time() const {
  const auto it = info.find("frame_time");
  double t = 1.0 / 30;
  if (it != info.end()) {
    try {
      std::size_t used = 0;
      t = std::stod(it->second, &used);
      if (used != it->second.size()) throw std::invalid_argument(it->second);
    } catch (const std::exception&) {
      t = -1;
    }
    if (!(t > 0 && t < 10)) {
      throw FormatError("crbm.info.frame_time '" + it->second + "' is not a frame time in seconds",
                        "model file", 0);
    }
  }
  return t * (has_pipeline ? pipeline.downsample_factor() : 1);
}

Generator ModelBundle::generator(std::int64_t streams, const SamplerConfig& config) {
  return Generator(layers(), styles, seeds, streams, config);
}

MotionStream ModelBundle::motion_stream(RootOrigin origin, const Motion* prefix) const {
  if (!has_pipeline)
    throw InvalidArgument("this model has no skeleton (it was trained on feature files)");
  return MotionStream(pipeline, frame_time(), origin, prefix);
}

ModelBundle::Continuation ModelBundle::continuation(const Motion& clip) const {
  if (!has_pipeline) throw InvalidArgument("continuing a clip needs a model trained on BVH motion");
  Continuation c;
  std::vector<double> raw;
  try {
    raw = pipeline.raw_features(clip, &c.origin);
  } catch (const InvalidArgument&) {
    throw InvalidArgument("the clip has another skeleton than the model's");
  }
  const std::int64_t rd = pipeline.raw_dim(),
                     frames = static_cast<std::int64_t>(raw.size()) / std::max<std::int64_t>(1, rd);
  int n = 0;
  for (const Model* m : const_cast<ModelBundle*>(this)->layers()) n += m->order();
  if (frames < n) {
    throw InvalidArgument("the clip has " + std::to_string(frames) +
                          " frames at the model's rate, fewer than the " + std::to_string(n) +
                          " frames of history the model needs");
  }
  // The root of the frame after the last: the start advanced through every frame's velocity,
  // as to_motion integrates it.
  c.origin = pipeline.advance(c.origin, raw.data(), frames);
  const auto features = pipeline.normalize(raw);
  const std::int64_t need = n * pipeline.dim();
  c.history.assign(features.end() - need, features.end());
  c.clip = downsample(clip, pipeline.downsample_factor());
  return c;
}

SafetensorsFile bundle_to_safetensors(ModelBundle& b) {
  SafetensorsFile out;
  out.metadata["crbm.format"] = std::to_string(kModelFormatVersion);
  out.metadata["crbm.version"] = CRBM_VERSION_STRING;
  out.metadata["crbm.model"] = b.type;
  if (b.dbn) {
    out.metadata["crbm.layers"] = std::to_string(b.dbn->layer_count());
    for (std::size_t i = 0; i < b.dbn->layer_count(); ++i) {
      put_model(out, b.dbn->layer(i), "layer" + std::to_string(i + 1) + ".");
    }
  } else {
    if (!b.model) throw InvalidArgument("save_model_file: the bundle holds no model");
    put_model(out, *b.model, "");
  }
  if (b.has_pipeline) {
    for (const auto& [k, v] : b.pipeline.to_metadata()) out.metadata[k] = v;
  }
  for (const auto& s : b.styles) {
    if (s.find('\n') != std::string::npos) throw InvalidArgument("a style name holds a line break");
  }
  out.metadata["crbm.styles"] = join_list(b.styles, "\n");
  for (const auto& [k, v] : b.info) out.metadata["crbm.info." + k] = v;
  const std::int64_t d = b.frame_dim(), n = b.history_frames();
  if (!b.ar_coefficients.empty()) {
    if (static_cast<std::int64_t>(b.ar_coefficients.size()) != (n * d + 1) * d) {
      throw InvalidArgument("the AR fit has " + std::to_string(b.ar_coefficients.size()) +
                            " coefficients, need " + std::to_string((n * d + 1) * d));
    }
    out.tensors.push_back({"ar.coefficients", n * d + 1, d,
                           std::vector<float>(b.ar_coefficients.begin(), b.ar_coefficients.end())});
  }
  for (const auto& [style, frames] : b.seeds) {
    if (static_cast<std::int64_t>(frames.size()) != n * d)
      throw InvalidArgument("a seed history has the wrong size");
    out.tensors.push_back({"seed." + style, n, d, frames});
  }
  return out;
}

void save_model_file(const std::string& path, ModelBundle& bundle) {
  write_safetensors(path, bundle_to_safetensors(bundle));
}

ModelBundle bundle_from_safetensors(Backend& backend, const SafetensorsFile& f,
                                    const std::string& source) {
  const auto format = f.metadata.find("crbm.format");
  if (format == f.metadata.end()) {
    throw FormatError("not a crbm model file (no crbm.format metadata)", source, 0);
  }
  if (format->second != std::to_string(kModelFormatVersion)) {
    throw FormatError("model-file format " + format->second + ", this crbm reads format " +
                          std::to_string(kModelFormatVersion),
                      source, 0);
  }
  ModelBundle b;
  const std::string& type = meta(f, "crbm.model", source);
  const auto& types = model_types();
  if (std::find(types.begin(), types.end(), type) == types.end()) {
    throw FormatError("model type '" + type + "' is not one of " + std::string(kModelTypeList),
                      source, 0);
  }
  Hyperparameters hyper;
  if (type == "cdbn") {
    const std::string& layers = meta(f, "crbm.layers", source);
    hyper["layers"] = layers;
    int count = 0;
    try {
      count = std::stoi(layers);
    } catch (const std::exception&) {
    }
    for (int i = 1; i <= std::clamp(count, 0, 100); ++i) {
      const Hyperparameters layer = hyperparameters_of(f, "layer" + std::to_string(i) + ".");
      hyper.insert(layer.begin(), layer.end());
    }
  } else {
    hyper = hyperparameters_of(f, "");
  }
  try {
    static_cast<ModelStack&>(b) = make_model(backend, type, hyper, HyperparameterSet::kComplete);
  } catch (const InvalidArgument& e) {
    throw FormatError(std::string("bad hyperparameters: ") + e.what(), source, 0);
  }
  if (b.dbn) {
    for (std::size_t i = 0; i < b.dbn->layer_count(); ++i) {
      get_parameters(b.dbn->layer(i), f, "layer" + std::to_string(i + 1) + ".", source);
    }
  } else {
    get_parameters(*b.model, f, "", source);
  }
  if (f.metadata.count("crbm.skeleton.bvh")) {
    b.pipeline = FeaturePipeline::from_metadata(f.metadata, source);
    b.has_pipeline = true;
    if (b.pipeline.dim() != b.frame_dim()) {
      throw FormatError("the feature pipeline gives " + std::to_string(b.pipeline.dim()) +
                            " dims, the model has " + std::to_string(b.frame_dim()),
                        source, 0);
    }
  }
  const std::string& styles = meta(f, "crbm.styles", source);
  std::stringstream in(styles);
  for (std::string s; std::getline(in, s);) b.styles.push_back(s);
  if (b.label_dim() > 0 && !b.styles.empty() &&
      static_cast<std::int64_t>(b.styles.size()) != b.label_dim()) {
    throw FormatError(std::to_string(b.styles.size()) + " style names for " +
                          std::to_string(b.label_dim()) + " labels",
                      source, 0);
  }
  for (const auto& t : f.tensors) {
    if (t.name == "ar.coefficients") {
      if (t.rows != b.history_frames() * b.frame_dim() + 1 || t.cols != b.frame_dim()) {
        throw FormatError("ar.coefficients is " + std::to_string(t.rows) + "x" +
                              std::to_string(t.cols) + ", need " +
                              std::to_string(b.history_frames() * b.frame_dim() + 1) + "x" +
                              std::to_string(b.frame_dim()),
                          source, 0);
      }
      b.ar_coefficients.assign(t.data.begin(), t.data.end());
      continue;
    }
    if (t.name.rfind("seed.", 0) != 0) continue;
    if (t.rows != b.history_frames() || t.cols != b.frame_dim()) {
      throw FormatError("seed history '" + t.name + "' is " + std::to_string(t.rows) + "x" +
                            std::to_string(t.cols) + ", need " +
                            std::to_string(b.history_frames()) + "x" +
                            std::to_string(b.frame_dim()),
                        source, 0);
    }
    b.seeds[t.name.substr(5)] = t.data;
  }
  for (const auto& [k, v] : f.metadata) {
    if (k.rfind("crbm.info.", 0) == 0) b.info[k.substr(10)] = v;
  }
  return b;
}

ModelBundle load_model_file(Backend& backend, const std::string& path) {
  return bundle_from_safetensors(backend, read_safetensors(path), path);
}

}  // namespace crbm
