// Conditional deep belief net (Taylor, Hinton & Roweis 2006): CRBMs stacked and trained greedily.
// Layer 1 is a Gaussian-visible CRBM on the motion; each layer above is a binary-visible CRBM
// trained on the hidden probabilities of the layer below over time (the "filtering
// distribution"), with its own order. Greedy training is train_dbn (training.hpp). Generation
// (Sampler) runs Gibbs in the top layer, then maps down deterministically through the lower layers.
#pragma once

#include <memory>
#include <vector>

#include "crbm/conditional_rbm.hpp"
#include "crbm/sequence_data.hpp"

namespace crbm {

struct CdbnLayerSpec {
  std::int64_t hidden = 150;
  int order = 3;
};

class CRBM_API ConditionalDbn {
 public:
  /// Layers bottom first (the demo: {150 hidden, order 3} twice). Throws InvalidArgument for
  /// fewer than two layers or a bad layer.
  ConditionalDbn(Backend& backend, std::int64_t visible, const std::vector<CdbnLayerSpec>& layers,
                 float learning_rate = 1e-3f, std::uint64_t seed = 1);

  std::size_t layer_count() const { return layers_.size(); }
  ConditionalRbm& layer(std::size_t i) { return *layers_.at(i); }
  /// The layers as the Sampler takes them (bottom first).
  std::vector<Model*> layer_pointers();
  /// Frames of history generation needs (the sum of the orders).
  int history_frames() const;

  /// Layer i's hidden probabilities at every frame of `input` with a full layer-i history: the
  /// data of layer i + 1 (same frame numbering; each sequence starts order_i frames later).
  SequenceData filter(std::size_t i, const SequenceData& input);

 private:
  Backend& backend_;
  std::vector<std::unique_ptr<ConditionalRbm>> layers_;
};

}  // namespace crbm
