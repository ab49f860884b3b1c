#include "model_setup.hpp"

#include <cmath>
#include <memory>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/io.hpp"
#include "crbm/model_factory.hpp"

namespace crbm::cli {

TrainingConfig training_config(const std::string& type, const TrainOptions& t) {
  TrainingConfig c = TrainingConfig::for_model(type);
  if (t.epochs > 0) c.epochs = t.epochs;
  if (t.cd > 0) c.cd_steps = t.cd;
  if (t.past_noise >= 0) c.past_noise = t.past_noise;
  c.batch_size = t.batch;
  c.learning_rate_scale = t.lr_scale;
  c.rate_decay_epochs = t.decay_epochs;
  c.final_rate_fraction = t.decay_to;
  c.average_epochs = t.average_epochs;
  c.divergence_retries = t.divergence_retries;
  c.halved_rate_epochs = t.halved_rate_epochs;
  c.chain_start = parse_chain_start(t.chain_start);
  c.seed = t.seed;
  c.validate();
  return c;
}

Hyperparameters model_hyperparameters(const ModelOptions& m) {
  // The options given, as the factory's hyperparameters; those left at 0 take its defaults.
  Hyperparameters h;
  const auto put = [&](const std::string& key, auto value) {
    if (value > 0) h[key] = std::to_string(value);
  };
  if (m.type == "cdbn") {
    put("layer1.hidden", m.hidden);
    put("layer1.order", m.order);
    put("layer2.hidden", m.hidden2);
    put("layer2.order", m.order2);
  } else {
    put("hidden", m.hidden);
    put("order", m.order);
  }
  if (m.type == "fcrbm" || m.type == "factored-crbm") {
    put("factors", m.factors);
    put("style_features", m.style_features);
    if (m.init_scale > 0) {
      std::ostringstream scale;
      scale.precision(9);
      scale << m.init_scale;
      h["init_scale"] = scale.str();
    }
    h["sharing"] = m.sharing;
    if (m.linear_ar) h["linear_autoregression"] = "1";
  } else if (m.linear_ar) {
    throw InvalidArgument("--linear-ar is for fcrbm and factored-crbm (the " + m.type +
                          " has its unfactored A already)");
  }
  if (m.type == "gated-crbm") put("max_gated_weight_bytes", m.max_gated_mib << 20);
  return h;
}

void StyleOptions::add_to(CLI::App* app) {
  app->add_option("--style", style, "One style");
  app->add_option("--blend", blend, "NAME=W,NAME=W: a mixture of styles");
  app->add_option("--transition", transition,
                  "NAME@FRAME,NAME@FRAME,...: move from style to style");
  app->add_option("--crossfade", crossfade, "Frames of cross-fade before each transition key (30)")
      ->check(NonNegative);
  app->add_option("--style-values", values, "v1,v2,...: raw label values (real-valued controls)");
}

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, sep);) out.push_back(item);
  return out;
}

double number(const std::string& text, const std::string& what) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw InvalidArgument(what + ": '" + text + "' is not a number");
  }
}

}  // namespace

LabelSchedule label_schedule(const StyleOptions& o, const std::vector<std::string>& styles,
                             std::int64_t labels) {
  const int given = !o.style.empty() + !o.blend.empty() + !o.transition.empty() + !o.values.empty();
  if (given > 1)
    throw InvalidArgument("give one of --style, --blend, --transition, --style-values");
  if (labels == 0) {
    if (given) throw InvalidArgument("this model takes no style labels");
    return {};
  }
  if (!o.values.empty()) {
    const auto items = split(o.values, ',');
    if (static_cast<std::int64_t>(items.size()) != labels) {
      throw InvalidArgument("--style-values needs " + std::to_string(labels) +
                            " comma-separated numbers");
    }
    std::vector<float> row;
    for (const auto& item : items)
      row.push_back(static_cast<float>(number(item, "--style-values")));
    return LabelSchedule::values(row);
  }
  if (!o.blend.empty()) {
    std::vector<std::pair<int, double>> weights;
    for (const auto& item : split(o.blend, ',')) {
      const auto eq = item.find('=');
      if (eq == std::string::npos)
        throw InvalidArgument("--blend wants NAME=WEIGHT,NAME=WEIGHT, got '" + item + "'");
      const double w = number(item.substr(eq + 1), "--blend weight");
      if (w < 0) throw InvalidArgument("--blend weights must be >= 0");
      weights.push_back({style_index(styles, item.substr(0, eq)), w});
    }
    double total = 0;
    for (const auto& [i, w] : weights) total += w;
    if (!(total > 0)) throw InvalidArgument("--blend weights must not all be 0");
    return LabelSchedule::blend(labels, weights);
  }
  if (!o.transition.empty()) {
    std::vector<LabelSchedule::Key> keys;
    for (const auto& item : split(o.transition, ',')) {
      const auto at = item.find('@');
      if (at == std::string::npos)
        throw InvalidArgument("--transition wants NAME@FRAME,NAME@FRAME, got '" + item + "'");
      const double f = number(item.substr(at + 1), "--transition frame");
      if (f < 0 || f != std::floor(f))
        throw InvalidArgument("--transition frames must be whole numbers >= 0");
      keys.push_back({static_cast<std::int64_t>(f), style_index(styles, item.substr(0, at))});
    }
    return LabelSchedule::transition(labels, keys, o.crossfade);
  }
  return LabelSchedule::style(labels, o.style.empty() ? 0 : style_index(styles, o.style));
}

}  // namespace crbm::cli
