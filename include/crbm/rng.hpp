// Random draws: stateless Philox4x32-10 (cl/philox.h) addressed by (seed, stream, offset).
//
// A draw of n elements consumes ceil(n / 4) Philox blocks starting at block `offset`; element j
// reads block offset + j / 4, lane j % 4. Every backend computes the same bits for the same draw.
// The counter lives on the host and is advanced without touching the device.
#pragma once

#include <cstdint>

namespace crbm {

/// Address of one random draw: key, independent stream, first Philox block.
struct RandomDraw {
  std::uint64_t seed = 0;
  std::uint64_t stream = 0;
  std::uint64_t offset = 0;
};

/// splitmix64: a small portable generator on the host, for choices such as a minibatch order
/// (std::shuffle and the standard distributions differ between standard libraries; this does
/// not). Advances `state` and returns the next value.
inline std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// Philox blocks a draw of `count` elements consumes: ceil(count / 4).
inline std::uint64_t draw_blocks(std::int64_t count) {
  return static_cast<std::uint64_t>((count + 3) / 4);
}

/// `draw` moved on by `draws` whole draws of `count` elements: the draw that many Rng::next(count)
/// calls later.
inline RandomDraw draw_after(RandomDraw draw, std::int64_t count, std::int64_t draws) {
  draw.offset += static_cast<std::uint64_t>(draws) * draw_blocks(count);
  return draw;
}

/// Hands out consecutive, non-overlapping draws of one (seed, stream).
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0, std::uint64_t stream = 0) : seed_(seed), stream_(stream) {}

  /// The next draw of `count` elements; advances the counter by ceil(count / 4) blocks.
  RandomDraw next(std::int64_t count) { return next_run(count, 1); }

  /// The first of `steps` consecutive draws of `count` elements each, advancing past all of them:
  /// the same as `steps` calls of next(count), as Backend::gibbs_hidden's steps read them.
  RandomDraw next_run(std::int64_t count, int steps) {
    const RandomDraw draw{seed_, stream_, offset_};
    offset_ = draw_after(draw, count, steps).offset;
    return draw;
  }

  std::uint64_t seed() const { return seed_; }
  std::uint64_t stream() const { return stream_; }
  /// Current block counter (saved in checkpoints so a resumed run continues the same stream).
  std::uint64_t offset() const { return offset_; }
  void set_offset(std::uint64_t offset) { offset_ = offset; }

 private:
  std::uint64_t seed_;
  std::uint64_t stream_;
  std::uint64_t offset_ = 0;
};

}  // namespace crbm
