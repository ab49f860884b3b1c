// Style-labelled motion datasets: BVH takes with their style, one feature pipeline fitted on all
// of them, sequences for training (one-hot labels), style balancing and splits by take.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/host_sequence.hpp"
#include "crbm/motion/bvh.hpp"
#include "crbm/motion/features.hpp"

namespace crbm {

/// Where style labels come from, tried in this order for every file:
///   1. `given` (file name -> style, e.g. from the command line);
///   2. a labels.csv with columns `file` and `style` (`labels_csv`, or labels.csv beside the file);
///   3. a JSON file beside the take ({"style": j}), j indexing style_label.txt in that folder
///      (or used as the name when there is none);
///   4. `pattern`: a regular expression whose first group, matched in the file name, is the style.
/// Files no source labels are unlabelled; a mix of labelled and unlabelled files is an error.
struct DatasetOptions {
  std::map<std::string, std::string> given;
  std::string labels_csv;
  std::string pattern;
  int downsample = 1;  ///< keep every k-th frame (120 -> 30 fps: 4)
  /// The body root's children's rotations in the heading frame (FeaturePipeline's constructor).
  bool children_in_heading_frame = false;
  /// What the body root's ground velocity features measure (FeaturePipeline's constructor).
  RootVelocity root_velocity = RootVelocity::kRoot;
  /// Each take low-passed by smooth_motion with this sigma in seconds (0: as read).
  double smooth_seconds = 0;
  /// How the pipeline scales the features (FeaturePipeline::fit).
  FeatureScale feature_scale = FeatureScale::kUnit;
  std::vector<std::string> styles;  ///< fixed style order (default: sorted names found)
};

struct Take {
  std::string path;
  std::string name;  ///< file name without folder
  int style = -1;    ///< index into MotionDataset::styles, -1 when unlabelled
  Motion motion;
  RootOrigin origin;  ///< where the take's root started
};

struct CRBM_API MotionDataset {
  std::vector<Take> takes;
  std::vector<std::string> styles;
  FeaturePipeline pipeline;
  double smooth_seconds = 0;  ///< the takes were smoothed with this sigma (DatasetOptions)

  /// Normalised feature sequences (one per take) with one-hot labels (none when unlabelled).
  std::vector<HostSequence> sequences() const;
  /// Training frames with a full history, as indices into the concatenation of `sequences` (this
  /// dataset's sequences(), in order, as upload_sequences lays them out), where takes of rarer
  /// styles are repeated so that every style has about as many frames as the largest.
  std::vector<std::int32_t> balanced_frames(const std::vector<HostSequence>& sequences,
                                            int order) const;
  /// Blends of two styles' takes for training (TrainingRunOptions::blend_takes, docs/motion.md):
  /// for the p-th pair of styles a < b (p counted from 0 in style order), the (p mod n_a)-th take
  /// of style a and the (p mod n_b)-th of style b (n_s: the takes of style s, in dataset
  /// order), each cut into gait cycles at gait_cycle_starts (of the downsampled take). Their
  /// i-th cycles are resampled to the rounded mean of the two lengths, by linear interpolation
  /// between neighbouring frames of `sequences` (this dataset's sequences(), one per take), and
  /// averaged with equal weights; every frame is labelled 1/2 a + 1/2 b. One sequence per pair
  /// with at least one cycle in common (named "blend A + B" by the takes' names); the rest are
  /// left out. Velocities and turns are per frame, so the blend moves at the mean of the two
  /// takes' speeds at each phase. InvalidArgument with fewer than two styles or another number
  /// of sequences than takes, and gait_cycle_starts' (no joint named like an ankle).
  std::vector<HostSequence> blended_sequences(const std::vector<HostSequence>& sequences) const;
  /// Frames per style (after downsampling).
  std::vector<std::int64_t> frames_per_style() const;
  /// Splits by take: the takes for which `held_out` is true form the second dataset. Both keep
  /// this dataset's styles and feature pipeline (fitted on all takes), so features agree.
  std::pair<MotionDataset, MotionDataset> split(
      const std::function<bool(const Take&)>& held_out) const;
};

/// Where a take's gait cycles begin: the first frame of every stretch of at least 1/6 s (5
/// frames at 30 fps) during which the first joint named like an ankle ("foot" or "ankle" in any
/// case; the foot clean-up's first leg) is in the lowest fifth of its height range over the
/// clip, i.e. where that foot comes down. Heights along the body's up axis (body_frame).
/// InvalidArgument, listing the joints, when none is named so, and for fewer than 2 frames.
CRBM_API std::vector<std::int64_t> gait_cycle_starts(const Motion& motion);

/// Parses a labels.csv (a header with columns `file` and `style`, then one row per file) into
/// file name -> style. FormatError with `source` and line on a missing column or a short row.
CRBM_API std::map<std::string, std::string> parse_labels_csv(const std::string& text,
                                                             const std::string& source);

/// The BVH files of `paths`: files as given, folders as every *.bvh inside (sorted).
/// InvalidArgument for a path that is neither, a folder without BVH files, or no path.
CRBM_API std::vector<std::string> list_bvh_files(const std::vector<std::string>& paths);

/// Loads BVH files and folders (every *.bvh inside, sorted), labels them, checks they share one
/// skeleton and fits the feature pipeline. Throws FormatError / InvalidArgument with the file.
CRBM_API MotionDataset load_motion_dataset(const std::vector<std::string>& paths,
                                           const DatasetOptions& options);
/// A dataset from takes already in memory (e.g. the built-in synthetic gaits).
CRBM_API MotionDataset make_motion_dataset(std::vector<Take> takes, std::vector<std::string> styles,
                                           int downsample = 1,
                                           bool children_in_heading_frame = false,
                                           FeatureScale scale = FeatureScale::kUnit,
                                           RootVelocity root_velocity = RootVelocity::kRoot);

}  // namespace crbm
