// The built-in synthetic gait set: a procedural walking skeleton (a real BVH hierarchy, 16 joints,
// Y up, centimetres, 30 fps) in named styles that differ in stride, cadence, arm swing, posture
// and bounce, deterministic from a seed. It is the demo's default data and the tests' data where
// no motion capture is at hand.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/motion/dataset.hpp"

namespace crbm {

/// The style names: normal, brisk, tired, bouncy, stiff.
CRBM_API const std::vector<std::string>& synthetic_gait_styles();
/// One take of `frames` frames in style `style` (an index into synthetic_gait_styles()); takes
/// with different seeds vary a little in every parameter, heading and turning.
CRBM_API Motion synthetic_gait(int style, std::int64_t frames, std::uint64_t seed);
/// `per_style` takes of every style, labelled, as a dataset (downsample 1).
CRBM_API MotionDataset synthetic_gait_dataset(int per_style, std::int64_t frames,
                                              std::uint64_t seed);

}  // namespace crbm
