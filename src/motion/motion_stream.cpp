#include "crbm/motion/motion_stream.hpp"

#include "crbm/error.hpp"

namespace crbm {

MotionStream::MotionStream(const FeaturePipeline& pipeline, double frame_time, RootOrigin origin,
                           const Motion* prefix)
    : pipeline_(pipeline), origin_(origin) {
  if (!(frame_time > 0)) throw InvalidArgument("MotionStream: the frame time must be > 0 seconds");
  motion_.skeleton = pipeline.skeleton();
  motion_.frame_time = frame_time;
  if (prefix) {
    if (prefix->skeleton.channel_count != motion_.skeleton.channel_count ||
        prefix->skeleton.joints.size() != motion_.skeleton.joints.size()) {
      throw InvalidArgument("MotionStream: the clip to continue has another skeleton");
    }
    motion_.values = prefix->values;
    motion_.frames = prefix->frames;
  }
}

std::vector<double> MotionStream::push(const float* features) {
  const std::int64_t dim = pipeline_.dim();
  const std::vector<double> raw =
      pipeline_.denormalize(std::vector<float>(features, features + dim));
  RootOrigin next;
  const Motion one = pipeline_.to_motion(raw, 1, origin_, motion_.frame_time, &next);
  std::vector<double> channels = one.values;
  // Euler angles continuous with the previous frame (+- 360 degrees), as to_motion keeps them
  // within a clip.
  const int count = motion_.skeleton.channel_count;
  if (motion_.frames > 0) {
    const double* previous = motion_.values.data() + (motion_.frames - 1) * count;
    for (const auto& joint : motion_.skeleton.joints) {
      for (std::size_t c = 0; c < joint.channels.size(); ++c) {
        if (!is_rotation(joint.channels[c])) continue;
        const auto i = static_cast<std::size_t>(joint.first_channel) + c;
        while (channels[i] - previous[i] > 180) channels[i] -= 360;
        while (channels[i] - previous[i] < -180) channels[i] += 360;
      }
    }
  }
  motion_.values.insert(motion_.values.end(), channels.begin(), channels.end());
  ++motion_.frames;
  if (keep_ > 0 && motion_.frames > keep_) {
    const std::int64_t drop = motion_.frames - keep_;
    motion_.values.erase(motion_.values.begin(), motion_.values.begin() + drop * count);
    motion_.frames = keep_;
  }
  origin_ = next;
  return channels;
}

void MotionStream::keep_last(std::int64_t frames) {
  if (frames < 0) throw InvalidArgument("MotionStream::keep_last: frames must be >= 0");
  keep_ = frames;
}

void MotionStream::push_frames(const std::vector<float>& features) {
  const std::int64_t dim = pipeline_.dim();
  if (static_cast<std::int64_t>(features.size()) % dim != 0) {
    throw InvalidArgument("MotionStream: " + std::to_string(features.size()) +
                          " values are not whole frames of " + std::to_string(dim));
  }
  for (std::size_t at = 0; at < features.size(); at += static_cast<std::size_t>(dim))
    push(features.data() + at);
}

}  // namespace crbm
