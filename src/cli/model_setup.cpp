#include "model_setup.hpp"

#include <memory>

#include "crbm/crbm.hpp"
#include "crbm/dbn.hpp"
#include "crbm/error.hpp"
#include "crbm/fcrbm.hpp"

namespace crbm::cli {

TrainingConfig training_config(const std::string& type, const TrainOptions& t) {
  TrainingConfig c = TrainingConfig::for_model(type);
  if (t.epochs > 0) c.epochs = t.epochs;
  if (t.cd > 0) c.cd_steps = t.cd;
  if (t.past_noise >= 0) c.past_noise = t.past_noise;
  c.batch_size = t.batch;
  c.learning_rate_scale = t.lr_scale;
  c.seed = t.seed;
  c.validate();
  return c;
}

ModelBundle make_bundle(Backend& be, const ModelOptions& m, std::int64_t dim, std::int64_t labels,
                        std::uint64_t seed) {
  ModelBundle b;
  b.type = m.type;
  const bool styled = m.type == "style-crbm" || m.type == "gated-crbm" || m.type == "fcrbm";
  if (styled && labels == 0) {
    throw InvalidArgument("a " + m.type + " needs style labels: give --labels, --label-pattern or --style, "
                          "or use --model crbm or factored-crbm");
  }
  if (m.type == "crbm" || m.type == "style-crbm" || m.type == "gated-crbm") {
    CrbmConfig c;
    c.visible = dim;
    if (m.hidden) c.hidden = m.hidden;
    if (m.order) c.order = m.order;
    c.labels = styled ? labels : 0;
    c.gated = m.type == "gated-crbm";
    if (m.max_gated_mib > 0) c.max_gated_weight_bytes = m.max_gated_mib << 20;
    c.seed = seed;
    b.model = std::make_unique<ConditionalRbm>(be, c);
  } else if (m.type == "fcrbm" || m.type == "factored-crbm") {
    FcrbmConfig c;
    c.visible = dim;
    c.labels = styled ? labels : 0;
    if (m.hidden) c.hidden = m.hidden;
    if (m.order) c.order = m.order;
    if (m.factors) c.factors = {m.factors, m.factors, m.factors};
    if (m.style_features) c.style_features = m.style_features;
    if (m.init_scale > 0) c.init_scale = m.init_scale;
    c.sharing = parse_sharing(m.sharing);
    c.seed = seed;
    b.model = std::make_unique<FactoredConditionalRbm>(be, c);
  } else if (m.type == "cdbn") {
    CdbnLayerSpec l1{m.hidden ? m.hidden : 150, m.order ? m.order : 3};
    CdbnLayerSpec l2{m.hidden2 ? m.hidden2 : 150, m.order2 ? m.order2 : 3};
    b.dbn = std::make_unique<ConditionalDbn>(be, dim, std::vector<CdbnLayerSpec>{l1, l2}, 1e-3f, seed);
  } else {
    throw InvalidArgument("--model must be one of " + std::string(kModelTypeList) + ", not '" + m.type + "'");
  }
  return b;
}

}  // namespace crbm::cli
