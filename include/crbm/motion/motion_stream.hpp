// Generated features back to motion, frame by frame: denormalise, turn exponential maps back into
// each joint's Euler channels (kept continuous over time), and integrate the body-centred root
// velocities into a world path. What the command line, the C API and Python share, so that a
// clean-up added here (e.g. of foot skate) reaches them all.
#pragma once

#include <cstdint>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/motion/bvh.hpp"
#include "crbm/motion/features.hpp"

namespace crbm {

class CRBM_API MotionStream {
 public:
  /// Frames of `pipeline`'s features at `frame_time` seconds each, whose root path starts at
  /// `origin`. With `prefix` (a clip on the pipeline's skeleton, e.g. the one being continued)
  /// the motion starts with its frames, and the Euler angles of the first pushed frame continue
  /// from its last. The pipeline must outlive the stream.
  MotionStream(const FeaturePipeline& pipeline, double frame_time, RootOrigin origin = {},
               const Motion* prefix = nullptr);

  /// Adds one frame of normalised features (pipeline.dim() values); returns its channel values
  /// (the skeleton's channel_count). The root moves on by this frame's velocity afterwards.
  std::vector<double> push(const float* features);
  /// Adds frames x pipeline.dim() normalised values.
  void push_frames(const std::vector<float>& features);

  /// Everything pushed so far, as a clip (the last keep_last() frames when that is set).
  const Motion& motion() const { return motion_; }
  /// Keeps only the last `frames` frames in motion() (at least 1: the next frame's angles
  /// continue from the last); 0, the default, keeps every frame. A stream that runs for hours
  /// (the C API's generators) keeps its memory flat this way.
  void keep_last(std::int64_t frames);
  /// Where the root stands for the next frame.
  const RootOrigin& origin() const { return origin_; }

 private:
  const FeaturePipeline& pipeline_;
  RootOrigin origin_;
  Motion motion_;
  std::int64_t keep_ = 0;
};

}  // namespace crbm
