// Foot clean-up for any clip: find the frames where a foot is planted, pin it there, and bend the
// leg to reach it with an analytic two-joint IK. A separate, optional step after generation (or
// on any BVH); it changes only the rotation channels of the legs' hip, knee, ankle and toe
// joints, and only around contacts. docs/motion.md describes the method and its options.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/motion/bvh.hpp"

namespace crbm {

struct FootCleanupOptions {
  /// Ankle joints by name, one per leg (the knee is its parent, the hip its grandparent, the toe
  /// its first child). Empty: every joint named like "foot" or "ankle" (any case) with a parent, a
  /// grandparent and a child, and no such joint above it in its chain.
  std::vector<std::string> ankles;
  /// A joint (ankle, toe or toe tip) is low while its height above the floor under it is below
  /// this fraction of the figure's standing height (1 cm for a figure 1.3 m tall).
  double height_fraction = 0.0075;
  /// A contact starts where the joint is low and its horizontal speed (over 1/15 s either side)
  /// is below this many standing heights per second, and lasts until the joint rises above
  /// twice the height limit or moves at four times this speed. It holds the joint at the median
  /// of its positions over the frames where it was low and slow.
  double speed_fraction = 0.25;
  /// A contact holds its joint only within this fraction of the standing height (horizontally)
  /// of where the clip has it: its frames further away at either end are left alone, so that a
  /// foot that really travels while low (a shuffle, a toe dragged through) is not held back.
  double max_slide = 0.06;
  /// The floor under a joint: its lowest height within this many seconds either side.
  double floor_window = 1.0;
  /// Seconds: contacts with fewer slow frames than this are ignored, and gaps this short between
  /// two contacts are bridged (at least one frame; 3 frames at 30 fps).
  double min_contact = 0.1;
  /// Seconds over which the correction fades in before a contact and out after it (4 frames at
  /// 30 fps, 16 at 120).
  double blend = 0.13;
};

/// A stretch of frames [begin, end) during which `joint` (an ankle, toe or toe tip) is planted.
struct FootContact {
  std::int64_t begin = 0, end = 0;
  int joint = -1;
  std::array<double, 3> pin{};  ///< where it is held (world coordinates)
};
/// One leg of the clean-up: its joints and its contacts. The tip (the toe's first child, -1 when
/// the toe has none or cannot rotate) is pinned by turning the toe.
struct CleanedLeg {
  int hip = -1, knee = -1, ankle = -1, toe = -1, tip = -1;
  std::vector<FootContact> contacts;
  double largest_correction = 0;  ///< the ankle's largest move, in the skeleton's unit
  double mean_correction = 0;     ///< the ankle's mean move over the frames the leg changed
  std::int64_t unreachable_frames =
      0;  ///< frames whose target was out of the leg's reach (clamped)
};
struct FootCleanupReport {
  std::vector<CleanedLeg> legs;
  std::int64_t frames_changed = 0;
};

/// Whether a joint's name says it is an ankle: it holds "foot" or "ankle" (any case). The
/// clean-up's legs and the gait cycles of training blends (gait_cycle_starts) find ankles so.
CRBM_API bool named_like_ankle(const std::string& name);
/// The legs the clean-up would use (hip, knee, ankle, toe; no contacts). InvalidArgument for a
/// name that is not a joint, a joint without a parent, grandparent and child, or no leg found
/// (listing the joints), and for a hip, knee or ankle without three rotation channels.
CRBM_API std::vector<CleanedLeg> cleanup_legs(const Skeleton& skeleton,
                                              const std::vector<std::string>& ankles = {});

/// The clip with its planted feet pinned (`report`, when given, says what changed).
/// InvalidArgument as cleanup_legs(), for fewer than 4 frames, non-finite values, a frame time
/// that is not positive, or settings out of range (naming them).
CRBM_API Motion clean_feet(const Motion& motion, const FootCleanupOptions& options = {},
                           FootCleanupReport* report = nullptr);

/// The report as JSON, as `crbm data clean-feet --json` prints it: {"frames_changed": n, "legs":
/// [{"ankle": name, "contacts": n, "mean_correction": x, "largest_correction": x,
/// "unreachable_frames": n}, ...]} (`motion` names the ankles).
CRBM_API std::string foot_cleanup_json(const Motion& motion, const FootCleanupReport& report);

}  // namespace crbm
