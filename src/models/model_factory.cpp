// The model factory: type name + hyperparameters (text) -> a model.
#include "crbm/model_factory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include "crbm/conditional_rbm.hpp"
#include "crbm/error.hpp"
#include "crbm/factored_conditional_rbm.hpp"
#include "crbm/text.hpp"

namespace crbm {
namespace {

constexpr long long kMaxSize = 1LL << 24;

// Reads hyperparameters and remembers which keys were read, so that unknown ones are refused.
class Reader {
 public:
  Reader(const Hyperparameters& h, HyperparameterSet set, std::string type)
      : h_(h), complete_(set == HyperparameterSet::kComplete), type_(std::move(type)) {}

  const std::string* text(const std::string& key, bool required) {
    used_.insert(key);
    const auto it = h_.find(key);
    if (it != h_.end()) return &it->second;
    if (required || complete_)
      throw InvalidArgument("a " + type_ + " needs hyperparameter '" + key + "'");
    return nullptr;
  }
  bool has(const std::string& key) const { return h_.count(key) != 0; }
  void mark(const std::string& key) { used_.insert(key); }

  template <typename T>
  void integer(const std::string& key, T& out, long long lo, long long hi, bool required = false) {
    const std::string* t = text(key, required);
    if (!t) return;
    long long v = 0;
    try {
      std::size_t used = 0;
      v = std::stoll(*t, &used);
      if (used != t->size()) throw std::invalid_argument(*t);
    } catch (const std::exception&) {
      throw InvalidArgument("hyperparameter '" + key + "' = '" + t->substr(0, 30) +
                            "' is not a whole number");
    }
    if (v < lo || v > hi) {
      throw InvalidArgument("hyperparameter '" + key + "' = " + *t + " is outside [" +
                            std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    out = static_cast<T>(v);
  }

  void real(const std::string& key, float& out) {
    const std::string* t = text(key, false);
    if (!t) return;
    try {
      std::size_t used = 0;
      const float v = std::stof(*t, &used);
      if (used != t->size() || !std::isfinite(v)) throw std::invalid_argument(*t);
      out = v;
    } catch (const std::exception&) {
      throw InvalidArgument("hyperparameter '" + key + "' = '" + t->substr(0, 30) +
                            "' is not a number");
    }
  }

  void seed(const std::string& key, std::uint64_t& out) {
    integer(key, out, 0, std::numeric_limits<long long>::max());
  }

  // Every key given was read.
  void check_all_used() const {
    for (const auto& [k, v] : h_) {
      if (!used_.count(k)) {
        throw UnknownHyperparameter(
            "hyperparameter '" + k + "' is not one of a " + type_ + "'s: " + join_list(used_), k,
            std::vector<std::string>(used_.begin(), used_.end()));
      }
    }
  }

 private:
  const Hyperparameters& h_;
  bool complete_;
  std::string type_;
  std::set<std::string> used_;
};

// The CRBM keys under `prefix` (a DBN layer's "layer2.", or "").
CrbmConfig read_crbm(Reader& r, const std::string& prefix, bool optional_labels_and_gating) {
  CrbmConfig c;
  r.integer(prefix + "visible", c.visible, 1, kMaxSize, prefix.empty());
  r.integer(prefix + "hidden", c.hidden, 1, kMaxSize);
  r.integer(prefix + "order", c.order, 1, 10000);
  // Files written before style labels and gating hold neither key: a plain CRBM.
  if (!optional_labels_and_gating || r.has(prefix + "labels"))
    r.integer(prefix + "labels", c.labels, 0, 1 << 20);
  r.mark(prefix + "labels");
  if (!optional_labels_and_gating || r.has(prefix + "gated")) {
    int gated = 0;
    r.integer(prefix + "gated", gated, 0, 1);
    c.gated = gated == 1;
  }
  r.mark(prefix + "gated");
  if (const std::string* vt = r.text(prefix + "visible_type", false)) {
    if (*vt != "gaussian" && *vt != "binary") {
      throw InvalidArgument("hyperparameter '" + prefix + "visible_type' = '" + vt->substr(0, 30) +
                            "' is not gaussian or binary");
    }
    c.visible_type = *vt == "gaussian" ? VisibleType::kGaussian : VisibleType::kBinary;
  }
  r.real(prefix + "learning_rate", c.learning_rate);
  r.seed(prefix + "seed", c.seed);
  r.mark(prefix + "max_gated_weight_bytes");
  return c;
}

}  // namespace

const std::vector<std::string>& model_types() {
  static const std::vector<std::string> types = {"crbm",          "style-crbm", "gated-crbm",
                                                 "factored-crbm", "fcrbm",      "cdbn"};
  return types;
}

bool model_type_takes_labels(const std::string& type) {
  return type == "style-crbm" || type == "gated-crbm" || type == "fcrbm";
}

std::vector<Model*> ModelStack::layers() {
  if (dbn) return dbn->layer_pointers();
  if (!model) throw InvalidArgument("the model stack holds no model");
  return {model.get()};
}

int ModelStack::history_frames() {
  int n = 0;
  for (Model* m : layers()) n += m->order();
  return n;
}

std::int64_t ModelStack::frame_dim() { return layers().front()->visible_dim(); }
std::int64_t ModelStack::label_dim() { return layers().back()->label_dim(); }

ModelStack make_model(Backend& backend, const std::string& type, const Hyperparameters& hyper,
                      HyperparameterSet set) {
  const auto& types = model_types();
  if (std::find(types.begin(), types.end(), type) == types.end()) {
    throw InvalidArgument("model type '" + type + "' is not one of " + std::string(kModelTypeList));
  }
  ModelStack out;
  out.type = type;
  Reader r(hyper, set, type);
  const bool complete = set == HyperparameterSet::kComplete;
  if (type == "crbm" || type == "style-crbm" || type == "gated-crbm") {
    CrbmConfig c;
    c.gated = type == "gated-crbm";
    const CrbmConfig given = read_crbm(r, "", complete);
    const bool gated_given = r.has("gated");
    c.visible = given.visible;
    c.hidden = given.hidden;
    c.order = given.order;
    c.labels = given.labels;
    if (gated_given) c.gated = given.gated;
    c.visible_type = given.visible_type;
    c.learning_rate = given.learning_rate;
    c.seed = given.seed;
    if (r.has("max_gated_weight_bytes")) {  // a limit, not a property of the model: files do not
                                            // hold it
      r.integer("max_gated_weight_bytes", c.max_gated_weight_bytes, 1,
                std::numeric_limits<long long>::max());
    }
    r.check_all_used();
    out.model = std::make_unique<ConditionalRbm>(backend, c);
  } else if (type == "fcrbm" || type == "factored-crbm") {
    FcrbmConfig c;
    r.integer("visible", c.visible, 1, kMaxSize, true);
    r.integer("hidden", c.hidden, 1, kMaxSize);
    r.integer("order", c.order, 1, 10000);
    r.integer("labels", c.labels, type == "fcrbm" ? 1 : 0, type == "fcrbm" ? 1 << 20 : 0,
              type == "fcrbm");
    r.integer("style_features", c.style_features, 1, 1 << 20);
    if (const std::string* f = r.text("factors", false)) {
      std::vector<std::int64_t> counts;
      std::stringstream in(*f);
      for (std::string item; std::getline(in, item, ',');) {
        try {
          std::size_t used = 0;
          const long long v = std::stoll(item, &used);
          if (used != item.size() || v < 1 || v > kMaxSize) throw std::invalid_argument(item);
          counts.push_back(v);
        } catch (const std::exception&) {
          counts.clear();
          break;
        }
      }
      if (counts.size() == 1) counts.assign(3, counts[0]);
      if (counts.size() != 3) {
        throw InvalidArgument(
            "hyperparameter 'factors' = '" + f->substr(0, 30) +
            "' is not one factor count or three (undirected, autoregressive, past)");
      }
      c.factors = {counts[0], counts[1], counts[2]};
    }
    if (const std::string* s = r.text("sharing", false)) c.sharing = parse_sharing(*s);
    r.real("fast_rate", c.fast_rate);
    r.real("slow_rate", c.slow_rate);
    r.real("init_scale", c.init_scale);
    // Files written before the unfactored term hold no key: a model without it.
    if (r.has("linear_autoregression")) {
      int linear = 0;
      r.integer("linear_autoregression", linear, 0, 1);
      c.linear_autoregression = linear == 1;
    }
    r.mark("linear_autoregression");
    r.seed("seed", c.seed);
    r.check_all_used();
    out.model = std::make_unique<FactoredConditionalRbm>(backend, c);
  } else {  // cdbn
    int count = 2;
    r.integer("layers", count, 2, 100, false);
    std::int64_t visible = 0;
    if (r.has("visible") || !complete) r.integer("visible", visible, 1, kMaxSize, true);
    std::vector<CdbnLayerSpec> specs;
    std::vector<CrbmConfig> configs;
    for (int i = 0; i < count; ++i) {
      const std::string prefix = "layer" + std::to_string(i + 1) + ".";
      CrbmConfig c = read_crbm(r, prefix, false);
      configs.push_back(c);
      specs.push_back({c.hidden, c.order});
    }
    if (visible == 0) visible = configs[0].visible;
    // What the stack sets for each layer: a file's own copies must agree with it.
    std::int64_t below = visible;
    for (int i = 0; i < count; ++i) {
      const std::string prefix = "layer" + std::to_string(i + 1) + ".";
      const CrbmConfig& c = configs[static_cast<std::size_t>(i)];
      if (r.has(prefix + "visible") && c.visible != below) {
        throw InvalidArgument("hyperparameter '" + prefix +
                              "visible' = " + std::to_string(c.visible) +
                              ", but the layer below gives " + std::to_string(below));
      }
      if (r.has(prefix + "labels") && c.labels != 0)
        throw InvalidArgument("a cdbn's layers take no labels ('" + prefix + "labels')");
      if (r.has(prefix + "gated") && c.gated)
        throw InvalidArgument("a cdbn's layers are not gated ('" + prefix + "gated')");
      const VisibleType want = i == 0 ? VisibleType::kGaussian : VisibleType::kBinary;
      if (r.has(prefix + "visible_type") && c.visible_type != want) {
        throw InvalidArgument("hyperparameter '" + prefix + "visible_type': layer " +
                              std::to_string(i + 1) + " of a cdbn has " +
                              (i == 0 ? "gaussian" : "binary") + " visibles");
      }
      below = c.hidden;
    }
    // The stack's rate and seed: "learning_rate" and "seed", else layer 1's.
    float rate = configs[0].learning_rate;
    std::uint64_t seed = configs[0].seed;
    if (r.has("learning_rate")) r.real("learning_rate", rate);
    if (r.has("seed")) r.seed("seed", seed);
    r.mark("learning_rate");
    r.mark("seed");
    r.check_all_used();
    out.dbn = std::make_unique<ConditionalDbn>(backend, visible, specs, rate, seed);
  }
  if (out.model && out.model->type() != type) {
    throw InvalidArgument("the type is '" + type + "' but its hyperparameters make a " +
                          out.model->type());
  }
  return out;
}

}  // namespace crbm
