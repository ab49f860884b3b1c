// BVH motion capture files: any hierarchy, 0-6 channels per joint in any order, End Sites, tabs
// and CRLF, fps from Frame Time. Read -> write -> read gives the same numbers (to the printed
// precision). Every problem is a FormatError with file and line.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "crbm/export.hpp"

namespace crbm {

/// A BVH channel: a translation or a rotation (degrees) about one axis.
enum class Channel : std::uint8_t {
  kXposition,
  kYposition,
  kZposition,
  kXrotation,
  kYrotation,
  kZrotation
};

CRBM_API const char* channel_name(Channel c);
inline bool is_rotation(Channel c) { return c >= Channel::kXrotation; }
/// 0, 1, 2 for X, Y, Z.
inline int channel_axis(Channel c) { return static_cast<int>(c) % 3; }

struct Joint {
  std::string name;  ///< "End Site" joints are named after their parent + "_End"
  int parent = -1;   ///< index of the parent joint, -1 for the root
  std::array<double, 3> offset{};
  std::vector<Channel> channels;
  bool end_site = false;  ///< an End Site (no channels, written as "End Site")
  int first_channel = 0;  ///< index of its first channel in a frame
};

/// The hierarchy: joints in file order (parents before children).
struct CRBM_API Skeleton {
  std::vector<Joint> joints;
  int channel_count = 0;
  /// The index of the joint called `name`, or -1.
  int find(const std::string& name) const;
  /// Number of joints that are not End Sites.
  int joint_count() const;
  /// Rotation order of a joint as text ("ZXY"), "" without rotation channels.
  std::string rotation_order(int joint) const;
};

struct Motion {
  Skeleton skeleton;
  double frame_time = 1.0 / 30;
  std::int64_t frames = 0;
  std::vector<double> values;  ///< frames x channel_count, row-major, as in the file
  double fps() const { return 1.0 / frame_time; }
  double value(std::int64_t frame, int channel) const {
    return values[static_cast<std::size_t>(frame * skeleton.channel_count + channel)];
  }
};

/// Parses BVH text; `source` names it in errors ("file:line: ...").
CRBM_API Motion parse_bvh(const std::string& text, const std::string& source);
CRBM_API Motion read_bvh(const std::string& path);
/// BVH text with `precision` significant digits.
CRBM_API std::string format_bvh(const Motion& motion, int precision = 9);
/// Writes atomically (temp file + rename).
CRBM_API void write_bvh(const std::string& path, const Motion& motion, int precision = 9);

}  // namespace crbm
