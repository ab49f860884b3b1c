// Synthetic multi-style time series for the learning tests: noisy coupled oscillators whose
// frequency, phase coupling and amplitude depend on the style label.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "crbm/sequence_data.hpp"

namespace crbm::test {

struct OscillatorStyle {
  double omega;  // radians per frame
  double phase;  // coupling between the two main channels
  double amp;    // amplitude of the second harmonic channel
};

inline const std::vector<OscillatorStyle>& oscillator_styles() {
  static const std::vector<OscillatorStyle> styles = {
      {0.12, 0.0, 0.3}, {0.22, 1.5708, 0.6}, {0.34, 3.1416, 0.9}};
  return styles;
}

/// `per_style` sequences of `frames` frames for each style (one-hot labels), D = 4.
inline std::vector<HostSequence> oscillator_sequences(int per_style, std::int64_t frames,
                                                      std::uint32_t seed, double noise = 0.05) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> start(0.0, 6.2832);
  const auto& styles = oscillator_styles();
  std::vector<HostSequence> out;
  for (std::size_t s = 0; s < styles.size(); ++s) {
    for (int k = 0; k < per_style; ++k) {
      HostSequence seq;
      seq.rows = frames;
      seq.dim = 4;
      seq.label_dim = static_cast<std::int64_t>(styles.size());
      seq.name = "style" + std::to_string(s) + "-" + std::to_string(k);
      const double t0 = start(gen);
      for (std::int64_t t = 0; t < frames; ++t) {
        const double a = styles[s].omega * static_cast<double>(t) + t0;
        const double x[4] = {std::sin(a), std::cos(a + styles[s].phase),
                             styles[s].amp * std::sin(2 * a),
                             0.5 * std::cos(a) * std::sin(a + styles[s].phase)};
        for (double v : x) seq.frames.push_back(static_cast<float>(v + noise * n01(gen)));
        for (std::size_t l = 0; l < styles.size(); ++l) seq.labels.push_back(l == s ? 1.0f : 0.0f);
      }
      out.push_back(std::move(seq));
    }
  }
  return out;
}

/// The same sequences without labels (for models that take none).
inline std::vector<HostSequence> without_labels(std::vector<HostSequence> seqs) {
  for (auto& s : seqs) {
    s.labels.clear();
    s.label_dim = 0;
  }
  return seqs;
}

/// Frequency estimate of channel 0 (radians per frame) from its zero crossings.
inline double crossing_frequency(const std::vector<float>& frames, std::int64_t dim,
                                 std::int64_t first, std::int64_t count, std::int64_t stride = 1,
                                 std::int64_t offset = 0) {
  int crossings = 0;
  for (std::int64_t t = first + 1; t < first + count; ++t) {
    const float a = frames[(t - 1) * dim * stride + offset], b = frames[t * dim * stride + offset];
    crossings += (a < 0) != (b < 0);
  }
  return 3.14159265 * crossings / static_cast<double>(count - 1);
}

}  // namespace crbm::test
