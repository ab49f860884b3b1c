// Measures of motion quality on clips (BVH motion), real or generated: the body root and the up
// axis found from the data, root speed, stride frequency, foot skate, joint steps and jerk,
// freezing, and a style classifier fitted on real takes. docs/evaluation.md defines each.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/motion/bvh.hpp"

namespace crbm {

struct MotionQualityOptions {
  /// Foot joints by name; empty: every joint (End Sites too) whose name holds "foot", "toe" or
  /// "ankle" (any case; "ToeBase" included).
  std::vector<std::string> feet;
  /// h0 of the contact weight w = clamp(2 - 2^(h / h0), 0, 1), as a fraction of the standing
  /// height (1.5%).
  double contact_fraction = 0.015;
  /// A foot-frame is planted when its contact weight exceeds this (planted_speed).
  double planted_weight = 0.9;
  /// The body root's joint index; -1: the clip's own choice (FeaturePipeline::choose_body_root,
  /// the first joint whose translation moves). evaluate_motion sets it to the choice most of
  /// the reference takes make, so that a take that hardly moves its hips is measured as one
  /// figure with the others.
  int body_root = -1;
};

/// The feet the measures use (joint indices); InvalidArgument naming a given name that is not a
/// joint, or when the name rule finds none (with the joints to choose from).
CRBM_API std::vector<int> foot_joints(const Skeleton& skeleton,
                                      const std::vector<std::string>& names = {});

/// One clip's measures. Lengths in the skeleton's unit, times in seconds.
struct MotionMeasures {
  std::int64_t frames = 0;
  double seconds = 0;
  bool finite = true;  ///< every channel value finite (else the rest is not measured)
  int body_root =
      -1;  ///< the first joint whose translation moves (else the first with position channels)
  int up_axis = 1;             ///< 0, 1, 2: the axis of the largest per-frame extent of the body
  double up_sign = 1;          ///< +1 when the feet lie at lower coordinates along it
  double standing_height = 0;  ///< mean per-frame extent of the body along the up axis
  /// h0 of contact_weight: options.contact_fraction times the standing height.
  double contact_height = 0;
  double root_speed = 0;  ///< mean horizontal speed of the body root
  double stride_frequency =
      0;                  ///< ground contacts per second of the feet that lift (mean): strides/s
  double foot_skate = 0;  ///< mean over feet and frames of the horizontal speed weighted by w
  /// Mean horizontal speed of the planted foot-frames (w > planted_weight): how fast a foot
  /// slides while it stands, apart from feet landing or lifting near the ground (0 when none).
  double planted_speed = 0;
  double planted_fraction = 0;  ///< the share of foot-frames that are planted
  /// How far the feet's ground level moves over the clip, in contact heights h0 (negative: it
  /// sinks): the lowest foot joint's lowest point in each second, the mean of the last quarter
  /// of those seconds minus the mean of the first quarter (shorter clips: quarters of their
  /// frames). On flat ground a walk keeps its level; a clip whose feet sink or rise lands its
  /// later steps away from the clip's lowest level, where they no longer count as planted, and
  /// its skate, planted speed and strides lose their meaning.
  double level_drift = 0;
  double max_joint_step =
      0;  ///< largest frame-to-frame step of any body joint relative to the root
  double mean_joint_step = 0;  ///< mean over frames of that frame's largest step
  double jerk = 0;         ///< mean |third time derivative| of joint positions relative to the root
  double joint_speed = 0;  ///< mean speed of the joints relative to the root
  /// Per frame: horizontal root speed, and mean joint speed relative to the root (frames - 1
  /// values each); per foot, per frame: height above its own lowest level and horizontal speed.
  std::vector<double> root_speed_series, joint_speed_series;
  std::vector<std::vector<double>> foot_height, foot_speed;
  std::vector<int> feet;
  std::vector<bool> body;  ///< per joint: the body root or below it (what the figure is)
};

/// The contact weight of a foot at height h above its own lowest level: clamp(2 - 2^(h / h0),
/// 0, 1) (1 on the ground, 0 from h0 up; 0 when h0 <= 0).
CRBM_API double contact_weight(double height, double h0);

/// Measures a clip (at least 4 frames).
CRBM_API MotionMeasures measure_motion(const Motion& motion,
                                       const MotionQualityOptions& options = {});

/// The longest stretch, in seconds, during which the clip is frozen: its root speed and its mean
/// joint speed (relative to the root) both below `fraction` of the reference's means.
CRBM_API double longest_freeze(const MotionMeasures& clip, const MotionMeasures& reference,
                               double fraction = 0.1);

/// Style statistics of a clip in windows of `window` frames (half overlapping): per window the
/// mean and spread of each joint's height and of its horizontal distance from the root, and the
/// root's and the joints' mean speeds, all divided by the standing height (so heading and
/// position do not count). One row per window.
CRBM_API std::vector<std::vector<double>> style_windows(const Motion& motion,
                                                        const MotionMeasures& measures,
                                                        std::int64_t window);

/// A linear classifier of styles from window statistics: standardised features, ridge least
/// squares onto one-hot styles; a clip's style is the one with the largest mean score over its
/// windows.
class CRBM_API StyleClassifier {
 public:
  /// Fits on windows[i] (rows of style_windows) labelled style[i] (0 .. styles - 1).
  StyleClassifier(const std::vector<std::vector<std::vector<double>>>& clips,
                  const std::vector<int>& style, int styles, double ridge = 1.0);
  /// The style of a clip's windows.
  int classify(const std::vector<std::vector<double>>& windows) const;

 private:
  int styles_ = 0;
  std::vector<double> mean_, scale_, weights_;  // weights: (features + 1) x styles
};

/// A clip and what it shows: a style of the reference, a blend "a+b" (50/50) or a transition
/// "a>b".
struct LabelledClip {
  std::string name;
  std::string style;
  Motion motion;
};

/// The measures of the clips of one style (means over its clips), beside the reference's.
struct StyleQuality {
  std::string style;
  int clips = 0, finite = 0;
  double root_speed = 0, stride_frequency = 0, foot_skate = 0, planted_speed = 0,
         planted_fraction = 0, max_joint_step = 0, mean_joint_step = 0, jerk = 0;
  double reference_root_speed = 0, reference_stride_frequency = 0, reference_foot_skate = 0,
         reference_planted_speed = 0, reference_planted_fraction = 0, reference_max_joint_step = 0,
         reference_jerk = 0;
  /// The level drift (h0) of the clip that drifts furthest, either way; the same over the
  /// style's reference takes.
  double level_drift = 0, reference_level_drift = 0;
  double speed_error = 0;     ///< root_speed / reference_root_speed - 1
  double stride_error = 0;    ///< stride_frequency / reference_stride_frequency - 1
  double skate_ratio = 0;     ///< foot_skate / reference_foot_skate
  double planted_ratio = 0;   ///< planted_speed / reference_planted_speed
  int recognised = 0;         ///< clips the classifier fitted on the reference calls this style
  double longest_freeze = 0;  ///< seconds, the longest over its clips
};

/// A 50/50 blend "a+b": where its speed and its style statistics lie on the way from a to b (0 at
/// a, 1 at b; between means in [0, 1]), a and b being the reference takes of the two styles.
/// When the generated clips also hold finite clips of a and of b (the model's own styles), the
/// same positions on the way from those: a diagnostic that tells a blend that leans to one style
/// from one whose styles are off. `between` is the reference's alone.
struct BlendQuality {
  std::string name, a, b;
  double speed_position = 0, pose_position = 0;
  bool between = false;     ///< both positions in [0, 1]
  bool own_styles = false;  ///< the generated clips hold finite clips of a and b
  double own_speed_position = 0, own_pose_position = 0;  ///< from those (own_styles only)
};

/// A transition "a>b": its largest joint step over the reference's largest (<= 1: no jump).
struct TransitionQuality {
  std::string name, a, b;
  double jump = 0;
  double longest_freeze = 0;
  /// No jump (false for a NaN jump, as a non-finite clip has).
  bool smooth() const { return jump <= 1.0; }
};

struct QualityReport {
  std::vector<StyleQuality> styles;  ///< generated styles found in the reference, in its order
  std::vector<BlendQuality> blends;
  std::vector<TransitionQuality> transitions;
  std::vector<std::string> reference_styles;
  int reference_recognised = 0, reference_clips = 0;  ///< the classifier on the reference itself
  double reference_max_joint_step = 0;
  int body_root = -1;  ///< the joint every clip was measured about (MotionQualityOptions)
  // Over every generated style clip:
  int clips = 0, recognised = 0, finite = 0;
  double mean_abs_speed_error = 0, mean_skate_ratio = 0, longest_freeze = 0;
};

/// Per-style targets for generated motion: root speed within `speed` (a fraction) of the style's
/// real takes, foot skate at most `skate` times theirs, and every clip recognised and finite.
/// With `strides` > 0, the stride rate (strides/s) must also lie within that fraction of the
/// takes': feet that barely step while the body moves on at the style's speed skate little and
/// meet the others. 0, the default, does not check it. With `level_drift` > 0, no clip of the
/// style may move its feet's ground level by more than that many contact heights
/// (MotionMeasures::level_drift): feet that sink land their later steps where they do not count
/// as planted, and skate little. 0, the default, does not check it.
struct MotionTargets {
  double speed = 0.10;
  double skate = 1.3;
  double strides = 0;
  double level_drift = 0;
};
/// What of a report meets the targets, in report order: the styles that meet the per-style
/// targets and those that miss them; the blends that do not lie between their two styles'
/// takes; the transitions (and long runs) with a jump (a step larger than the data's largest)
/// or a freeze (docs/evaluation.md defines each).
struct TargetsMet {
  std::vector<std::string> met, missed;         ///< styles
  std::vector<std::string> blends_missed;       ///< blend clip names
  std::vector<std::string> transitions_missed;  ///< transition clip names
  /// Every style, blend and transition the report holds meets its target.
  bool all_met() const {
    return missed.empty() && blends_missed.empty() && transitions_missed.empty();
  }
};
/// InvalidArgument unless speed and skate are positive and strides and level drift at least 0
/// (targets_met checks it too; front ends call it before measuring).
CRBM_API void check_targets(const MotionTargets& targets);
CRBM_API TargetsMet targets_met(const QualityReport& report, const MotionTargets& targets = {});

/// A page of plots for a report: per style, the first generated clip's and the first reference
/// take's first foot, its height and horizontal speed over the first frames (real against
/// generated), and bars of root speed and foot skate per style. Self-contained HTML with SVG.
CRBM_API std::string quality_page_html(const QualityReport& report,
                                       const std::vector<LabelledClip>& generated,
                                       const std::vector<LabelledClip>& reference,
                                       const MotionQualityOptions& options = {});

/// The body root most of the reference takes choose (FeaturePipeline::choose_body_root; ties go
/// to the first joint; -1 for no take): evaluate_motion measures every clip with it unless the
/// options fix one (QualityReport::body_root), and quality_page_html draws with the report's.
CRBM_API int reference_body_root(const std::vector<LabelledClip>& reference);

/// Measures `generated` against `reference` (real takes labelled with their styles, at least
/// two styles). The style classifier is fitted on `classifier_takes` (e.g. the training takes,
/// when the reference is one held-out take per style), or on the reference when that is empty.
/// InvalidArgument for a generated clip whose style, or a blend's or transition's styles, the
/// reference does not have (naming them), or clips on different skeletons.
CRBM_API QualityReport evaluate_motion(const std::vector<LabelledClip>& generated,
                                       const std::vector<LabelledClip>& reference,
                                       const MotionQualityOptions& options = {},
                                       const std::vector<LabelledClip>& classifier_takes = {});

/// The report as JSON, as `crbm evaluate --json` prints it: the overall figures, "targets"
/// (the targets and the styles that meet and miss them), and per style, blend and transition
/// every measure under its field's name.
CRBM_API std::string quality_report_json(const QualityReport& report,
                                         const MotionTargets& targets = {});

/// Generated clips and real takes in BVH files and folders, labelled as `crbm evaluate` labels
/// them. Reference (and classifier) takes: `reference_labels` (a labels.csv; default one beside
/// them), else `reference_pattern`. Generated files: `given` (file name -> style, "A+B" for a
/// 50/50 blend, "A>B" for a transition), `labels_csv`, `pattern`; with neither of the last two,
/// a file no entry of `given` names is labelled by its name: "<style>", "<style>-2" or "_2",
/// "blend_<a>_<b>", "transition_<a>_<b>".
struct MotionFiles {
  std::vector<std::string> generated, reference, classifier;
  std::map<std::string, std::string> given;
  std::string labels_csv, pattern, reference_labels, reference_pattern;
};
/// What evaluate_motion_files measured, with the clips (for quality_page_html).
struct MotionEvaluation {
  QualityReport report;
  std::vector<LabelledClip> generated, reference;
};
/// Loads the files and runs evaluate_motion. InvalidArgument for reference takes without two
/// styles, or a generated file whose style cannot be told (naming it and how to label it).
CRBM_API MotionEvaluation evaluate_motion_files(const MotionFiles& files,
                                                const MotionQualityOptions& options = {});

}  // namespace crbm
