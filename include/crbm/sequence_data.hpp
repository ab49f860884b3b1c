// Training data on the device: every sequence's frames concatenated, labels per frame, and the
// frames that have a full history inside their own sequence (the only ones CD trains on).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "crbm/backend.hpp"
#include "crbm/export.hpp"
#include "crbm/host_sequence.hpp"

namespace crbm {

/// Sequences on a backend, uploaded once.
struct CRBM_API SequenceData {
  Tensor frames;                      ///< T x D, all sequences one after another
  Tensor labels;                      ///< T x L, or empty
  std::vector<std::int64_t> starts;   ///< first frame of each sequence
  std::vector<std::int64_t> lengths;  ///< frames of each sequence
  std::int64_t dim() const { return frames.cols(); }
  std::int64_t label_dim() const { return labels.empty() ? 0 : labels.cols(); }
  std::int64_t total_frames() const { return frames.rows(); }
  /// Frames t with `order` frames of history inside their sequence (t - order >= its start).
  std::vector<std::int32_t> valid_frames(int order) const;
};

/// Uploads sequences (all with the same dim and label_dim). Throws InvalidArgument on
/// mismatched shapes or an empty list.
CRBM_API SequenceData upload_sequences(Backend& backend,
                                       const std::vector<HostSequence>& sequences);

}  // namespace crbm
