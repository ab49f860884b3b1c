#include "crbm/sequence_data.hpp"

#include <limits>

#include "crbm/error.hpp"

namespace crbm {

std::vector<std::int32_t> SequenceData::valid_frames(int order) const {
  std::vector<std::int32_t> out;
  for (std::size_t s = 0; s < starts.size(); ++s) {
    for (std::int64_t t = order; t < lengths[s]; ++t) {
      out.push_back(static_cast<std::int32_t>(starts[s] + t));
    }
  }
  return out;
}

SequenceData upload_sequences(Backend& backend, const std::vector<HostSequence>& sequences) {
  if (sequences.empty()) throw InvalidArgument("upload_sequences: no sequences");
  const std::int64_t dim = sequences[0].dim, label_dim = sequences[0].label_dim;
  std::int64_t total = 0;
  for (const auto& s : sequences) {
    const std::string who =
        s.name.empty() ? std::string("a sequence") : "sequence '" + s.name + "'";
    if (s.dim != dim || s.label_dim != label_dim) {
      throw InvalidArgument("upload_sequences: " + who + " has " + std::to_string(s.dim) +
                            " dims and " + std::to_string(s.label_dim) + " labels, the first has " +
                            std::to_string(dim) + " and " + std::to_string(label_dim));
    }
    if (static_cast<std::int64_t>(s.frames.size()) != s.rows * s.dim ||
        static_cast<std::int64_t>(s.labels.size()) != s.rows * s.label_dim) {
      throw InvalidArgument("upload_sequences: " + who + " holds the wrong number of values");
    }
    total += s.rows;
  }
  if (total >= std::numeric_limits<std::int32_t>::max()) {
    throw InvalidArgument("upload_sequences: too many frames for 32-bit frame indices");
  }
  SequenceData data;
  std::vector<float> frames, labels;
  frames.reserve(static_cast<std::size_t>(total * dim));
  labels.reserve(static_cast<std::size_t>(total * label_dim));
  for (const auto& s : sequences) {
    data.starts.push_back(static_cast<std::int64_t>(frames.size()) /
                          std::max<std::int64_t>(dim, 1));
    data.lengths.push_back(s.rows);
    frames.insert(frames.end(), s.frames.begin(), s.frames.end());
    labels.insert(labels.end(), s.labels.begin(), s.labels.end());
  }
  data.frames = backend.alloc(total, dim);
  backend.upload(data.frames, frames.data(), frames.size());
  if (label_dim > 0) {
    data.labels = backend.alloc(total, label_dim);
    backend.upload(data.labels, labels.data(), labels.size());
  }
  return data;
}

}  // namespace crbm
