#include "crbm/model_file.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "crbm/crbm.hpp"
#include "crbm/error.hpp"
#include "crbm/fcrbm.hpp"
#include "crbm/io.hpp"
#include "crbm/version.hpp"

namespace crbm {
namespace {

const std::string& meta(const SafetensorsFile& f, const std::string& key, const std::string& source) {
  const auto it = f.metadata.find(key);
  if (it == f.metadata.end()) throw FormatError("missing metadata '" + key + "'", source, 0);
  return it->second;
}

long long integer(const SafetensorsFile& f, const std::string& key, const std::string& source,
                  long long lo, long long hi) {
  const std::string& text = meta(f, key, source);
  long long v = 0;
  try {
    std::size_t used = 0;
    v = std::stoll(text, &used);
    if (used != text.size()) throw std::invalid_argument(text);
  } catch (const std::exception&) {
    throw FormatError("metadata '" + key + "' = '" + text.substr(0, 30) + "' is not a whole number", source, 0);
  }
  if (v < lo || v > hi) {
    throw FormatError("metadata '" + key + "' = " + text + " is outside [" + std::to_string(lo) + ", " +
                          std::to_string(hi) + "]", source, 0);
  }
  return v;
}

float real(const SafetensorsFile& f, const std::string& key, const std::string& source) {
  const std::string& text = meta(f, key, source);
  try {
    std::size_t used = 0;
    const float v = std::stof(text, &used);
    if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw FormatError("metadata '" + key + "' = '" + text.substr(0, 30) + "' is not a number", source, 0);
  }
}

void put_model(SafetensorsFile& out, const Model& m, const std::string& prefix) {
  for (const auto& [k, v] : m.hyperparameters()) out.metadata["crbm." + prefix + "hyper." + k] = v;
  for (const auto& p : m.parameters()) {
    out.tensors.push_back(download_record(m.backend(), prefix + p.name, p.value));
    if (!p.shared_as.empty()) out.metadata["crbm." + prefix + "shared." + p.name] = p.shared_as;
  }
}

void get_parameters(Model& m, const SafetensorsFile& f, const std::string& prefix, const std::string& source) {
  for (auto& p : m.parameters()) upload_record(m.backend(), f.find(prefix + p.name, source), p.value, source);
}

CrbmConfig crbm_config(const SafetensorsFile& f, const std::string& prefix, const std::string& source) {
  CrbmConfig c;
  const std::string h = "crbm." + prefix + "hyper.";
  c.visible = integer(f, h + "visible", source, 1, 1 << 24);
  c.hidden = integer(f, h + "hidden", source, 1, 1 << 24);
  c.order = static_cast<int>(integer(f, h + "order", source, 1, 10000));
  // Files before style labels and gating hold neither key: a plain CRBM.
  c.labels = f.metadata.count(h + "labels") ? integer(f, h + "labels", source, 0, 1 << 20) : 0;
  c.gated = f.metadata.count(h + "gated") && integer(f, h + "gated", source, 0, 1) == 1;
  const std::string& vt = meta(f, h + "visible_type", source);
  if (vt != "gaussian" && vt != "binary") throw FormatError("visible_type '" + vt + "' is not gaussian or binary", source, 0);
  c.visible_type = vt == "gaussian" ? VisibleType::kGaussian : VisibleType::kBinary;
  c.learning_rate = real(f, h + "learning_rate", source);
  c.seed = static_cast<std::uint64_t>(integer(f, h + "seed", source, 0, std::numeric_limits<long long>::max()));
  return c;
}

}  // namespace

std::vector<Model*> ModelBundle::layers() {
  if (dbn) return dbn->layer_pointers();
  return {model.get()};
}

int ModelBundle::history_frames() {
  int n = 0;
  for (Model* m : layers()) n += m->order();
  return n;
}

std::int64_t ModelBundle::frame_dim() { return layers().front()->visible_dim(); }
std::int64_t ModelBundle::label_dim() { return layers().back()->label_dim(); }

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
  std::string styles;
  for (const auto& s : b.styles) {
    if (s.find('\n') != std::string::npos) throw InvalidArgument("a style name holds a line break");
    styles += (styles.empty() ? "" : "\n") + s;
  }
  out.metadata["crbm.styles"] = styles;
  for (const auto& [k, v] : b.info) out.metadata["crbm.info." + k] = v;
  const std::int64_t d = b.frame_dim(), n = b.history_frames();
  for (const auto& [style, frames] : b.seeds) {
    if (static_cast<std::int64_t>(frames.size()) != n * d) throw InvalidArgument("a seed history has the wrong size");
    out.tensors.push_back({"seed." + style, n, d, frames});
  }
  return out;
}

void save_model_file(const std::string& path, ModelBundle& bundle) {
  write_safetensors(path, bundle_to_safetensors(bundle));
}

ModelBundle bundle_from_safetensors(Backend& backend, const SafetensorsFile& f, const std::string& source) {
  const auto format = f.metadata.find("crbm.format");
  if (format == f.metadata.end()) {
    throw FormatError("not a crbm model file (no crbm.format metadata)", source, 0);
  }
  if (format->second != std::to_string(kModelFormatVersion)) {
    throw FormatError("model-file format " + format->second + ", this crbm reads format " +
                          std::to_string(kModelFormatVersion), source, 0);
  }
  ModelBundle b;
  b.type = meta(f, "crbm.model", source);
  if (b.type == "crbm" || b.type == "style-crbm" || b.type == "gated-crbm") {
    try {
      b.model = std::make_unique<ConditionalRbm>(backend, crbm_config(f, "", source));
    } catch (const InvalidArgument& e) {
      throw FormatError(std::string("bad hyperparameters: ") + e.what(), source, 0);
    }
    if (b.model->type() != b.type) {
      throw FormatError("the file says '" + b.type + "' but its hyperparameters make a " + b.model->type(), source, 0);
    }
    get_parameters(*b.model, f, "", source);
  } else if (b.type == "fcrbm" || b.type == "factored-crbm") {
    FcrbmConfig c;
    const std::string h = "crbm.hyper.";
    c.visible = integer(f, h + "visible", source, 1, 1 << 24);
    c.hidden = integer(f, h + "hidden", source, 1, 1 << 24);
    c.order = static_cast<int>(integer(f, h + "order", source, 1, 10000));
    c.labels = integer(f, h + "labels", source, b.type == "fcrbm" ? 1 : 0, b.type == "fcrbm" ? 1 << 20 : 0);
    c.style_features = integer(f, h + "style_features", source, 1, 1 << 20);
    const std::string& factors = meta(f, h + "factors", source);
    std::stringstream in(factors);
    std::string item;
    for (auto& v : c.factors) {
      if (!std::getline(in, item, ',')) throw FormatError("factors '" + factors + "' is not three numbers", source, 0);
      try {
        v = std::stoll(item);
      } catch (const std::exception&) {
        throw FormatError("factors '" + factors + "' is not three numbers", source, 0);
      }
    }
    try {
      c.sharing = parse_sharing(meta(f, h + "sharing", source));
    } catch (const InvalidArgument& e) {
      throw FormatError(e.what(), source, 0);
    }
    c.fast_rate = real(f, h + "fast_rate", source);
    c.slow_rate = real(f, h + "slow_rate", source);
    c.init_scale = real(f, h + "init_scale", source);
    c.seed = static_cast<std::uint64_t>(integer(f, h + "seed", source, 0, std::numeric_limits<long long>::max()));
    try {
      b.model = std::make_unique<FactoredConditionalRbm>(backend, c);
    } catch (const InvalidArgument& e) {
      throw FormatError(std::string("bad hyperparameters: ") + e.what(), source, 0);
    }
    get_parameters(*b.model, f, "", source);
  } else if (b.type == "cdbn") {
    const auto layers = integer(f, "crbm.layers", source, 2, 100);
    std::vector<CdbnLayerSpec> specs;
    std::vector<CrbmConfig> configs;
    for (long long i = 0; i < layers; ++i) {
      configs.push_back(crbm_config(f, "layer" + std::to_string(i + 1) + ".", source));
      specs.push_back({configs.back().hidden, configs.back().order});
    }
    b.dbn = std::make_unique<ConditionalDbn>(backend, configs[0].visible, specs, configs[0].learning_rate,
                                             configs[0].seed);
    for (long long i = 0; i < layers; ++i) {
      get_parameters(b.dbn->layer(static_cast<std::size_t>(i)), f, "layer" + std::to_string(i + 1) + ".", source);
    }
  } else {
    throw FormatError("model type '" + b.type + "' is not one of " + std::string(kModelTypeList), source, 0);
  }
  if (f.metadata.count("crbm.skeleton.bvh")) {
    b.pipeline = FeaturePipeline::from_metadata(f.metadata, source);
    b.has_pipeline = true;
    if (b.pipeline.dim() != b.frame_dim()) {
      throw FormatError("the feature pipeline gives " + std::to_string(b.pipeline.dim()) +
                            " dims, the model has " + std::to_string(b.frame_dim()), source, 0);
    }
  }
  const std::string& styles = meta(f, "crbm.styles", source);
  std::stringstream in(styles);
  for (std::string s; std::getline(in, s);) b.styles.push_back(s);
  if (b.label_dim() > 0 && !b.styles.empty() && static_cast<std::int64_t>(b.styles.size()) != b.label_dim()) {
    throw FormatError(std::to_string(b.styles.size()) + " style names for " + std::to_string(b.label_dim()) +
                          " labels", source, 0);
  }
  for (const auto& t : f.tensors) {
    if (t.name.rfind("seed.", 0) != 0) continue;
    if (t.rows != b.history_frames() || t.cols != b.frame_dim()) {
      throw FormatError("seed history '" + t.name + "' is " + std::to_string(t.rows) + "x" +
                            std::to_string(t.cols) + ", need " + std::to_string(b.history_frames()) + "x" +
                            std::to_string(b.frame_dim()), source, 0);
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
