#include "crbm/conditional_dbn.hpp"

#include "crbm/error.hpp"

namespace crbm {

ConditionalDbn::ConditionalDbn(Backend& backend, std::int64_t visible,
                               const std::vector<CdbnLayerSpec>& layers, float learning_rate,
                               std::uint64_t seed)
    : backend_(backend) {
  if (layers.size() < 2) {
    throw InvalidArgument("CDBN: needs at least two layers, got " + std::to_string(layers.size()));
  }
  std::int64_t below = visible;
  for (std::size_t i = 0; i < layers.size(); ++i) {
    CrbmConfig c;
    c.visible = below;
    c.hidden = layers[i].hidden;
    c.order = layers[i].order;
    c.visible_type = i == 0 ? VisibleType::kGaussian : VisibleType::kBinary;
    c.learning_rate = learning_rate;
    c.seed = seed + i;
    layers_.push_back(std::make_unique<ConditionalRbm>(backend, c));
    below = c.hidden;
  }
}

std::vector<Model*> ConditionalDbn::layer_pointers() {
  std::vector<Model*> out;
  for (auto& l : layers_) out.push_back(l.get());
  return out;
}

int ConditionalDbn::history_frames() const {
  int n = 0;
  for (const auto& l : layers_) n += l->order();
  return n;
}

SequenceData ConditionalDbn::filter(std::size_t i, const SequenceData& input) {
  ConditionalRbm& m = layer(i);
  const int n = m.order();
  SequenceData out;
  out.frames = backend_.alloc(input.total_frames(), m.hidden_dim());
  backend_.fill(out.frames, 0.0f);
  for (std::size_t s = 0; s < input.starts.size(); ++s) {
    out.starts.push_back(input.starts[s] + n);
    out.lengths.push_back(std::max<std::int64_t>(0, input.lengths[s] - n));
  }
  // Every frame t >= n in one pass, batch by batch: rows that straddle a sequence start are
  // computed too but lie outside every output sequence, so nothing reads them.
  const std::int64_t total = input.total_frames() - n;
  if (total <= 0) return out;
  std::vector<std::int32_t> all(static_cast<std::size_t>(total));
  for (std::int64_t t = 0; t < total; ++t)
    all[static_cast<std::size_t>(t)] = static_cast<std::int32_t>(t + n);
  Tensor index = backend_.alloc(total, 1, DType::kI32);
  backend_.upload(index, all.data(), all.size());
  const std::int64_t chunk = 1000;
  m.reserve(chunk);
  Tensor v = backend_.alloc(chunk, m.visible_dim()),
         past = backend_.alloc(chunk, n * m.visible_dim());
  for (std::int64_t first = 0; first < total; first += chunk) {
    const std::int64_t c = std::min(chunk, total - first);
    const Tensor idx = index.rows(first, c);
    Batch batch{v.rows(0, c), past.rows(0, c), Tensor()};
    backend_.gather_rows(input.frames, idx, batch.visible);
    backend_.gather_history(input.frames, idx, n, batch.past);
    m.condition(batch);
    m.up(batch.visible, out.frames.rows(first + n, c), Tensor(), RandomDraw{});
  }
  return out;
}

}  // namespace crbm
