// A sequence of frames on the host: what the motion pipeline and the feature-file readers
// produce, and what upload_sequences (sequence_data.hpp) puts on a device.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace crbm {

/// One sequence on the host: frames x dim values (row-major), optionally labels x label_dim.
struct HostSequence {
  std::vector<float> frames;  ///< rows * dim
  std::int64_t rows = 0;
  std::int64_t dim = 0;
  std::vector<float> labels;  ///< rows * label_dim, or empty
  std::int64_t label_dim = 0;
  std::string name;  ///< where it came from (for messages)
};

}  // namespace crbm
