// The feature representation the models learn (docs/motion.md), and its
// exact inverse:
//   1. downsample by an integer factor (keep every k-th frame);
//   2. every joint rotation -> exponential map, kept continuous over time;
//   3. the body root (the first joint with position channels, e.g. Hips) -> body-centred:
//      ground-plane velocity in the heading frame (forward, lateral), height, heading change per
//      frame, and the remaining tilt (two angles); the last frame repeats the previous velocities;
//   4. drop dimensions that never change; z-score the rest (optionally weighted by how far each
//      moves the body, FeatureScale::kKinematic).
// The inverse un-normalises, reinserts the constants, integrates heading and velocity from a
// RootOrigin back to a world trajectory, and writes Euler angles in each joint's channel order.
// The vertical axis is Y.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/motion/bvh.hpp"

namespace crbm {

/// Where a body-centred trajectory starts: heading (radians about +Y) and ground position.
struct RootOrigin {
  double heading = 0;
  double x = 0;
  double z = 0;
  /// Which joint stands at (x, z) on the ground: -1 the body root (where every trajectory
  /// starts); within a trajectory under RootVelocity::kFoot, the foot joint that carries the
  /// body, as FeaturePipeline::advance returns it.
  int anchor = -1;
};

/// What the body root's two ground velocity features measure (in the heading frame, from one
/// frame to the next).
///   kRoot: the body root's own move.
///   kFoot: the move of the frame's lowest foot joint (an ankle, toe or toe tip, as the foot
///     clean-up finds the legs); back from features, the root is placed where that joint's move
///     and the next frame's pose put it. A planted foot then stays where it is unless the
///     features say it moves, whatever the legs' angles do.
enum class RootVelocity { kRoot, kFoot };
/// "root" or "foot"; and back (InvalidArgument naming the choices).
CRBM_API std::string root_velocity_name(RootVelocity velocity);
CRBM_API RootVelocity parse_root_velocity(const std::string& name);

/// How the kept features are scaled after centring.
///   kUnit: each divided by its standard deviation (unit variance, as in the releases).
///   kKinematic: each z-score then multiplied by a weight for how far one standard deviation of
///     it moves the body: the RMS move of every joint (End Sites included) when the feature grows
///     by one standard deviation at a frame and the one before it, over every 10th frame of the
///     training takes (so a velocity counts by the step it makes, a thigh by the leg it swings).
///     The weights are divided by their RMS, raised to at least 0.25 and divided by their RMS
///     again, so the features' total variance stays the number of features. A model of unit
///     variance visibles then treats an error of a thigh as the error of the foot it moves.
enum class FeatureScale { kUnit, kKinematic };
/// "unit" or "kinematic"; and back (InvalidArgument naming the choices).
CRBM_API std::string feature_scale_name(FeatureScale scale);
CRBM_API FeatureScale parse_feature_scale(const std::string& name);

/// Every k-th frame of a motion (frame time times k). k = 1 returns a copy.
CRBM_API Motion downsample(const Motion& motion, int k);

class CRBM_API FeaturePipeline {
 public:
  /// An empty pipeline (no skeleton); assign a real one before use.
  FeaturePipeline() = default;
  /// A pipeline for motions on `skeleton`, downsampled by `downsample` (>= 1), body-centred on
  /// joint `body_root` (-1: the first joint with position channels). With
  /// `children_in_heading_frame`, the rotations of the body root's children (the thighs and the
  /// spine of a Hips root) are measured in the heading frame (their world rotation without the
  /// heading) rather than relative to the body root, so that the root's tilt does not swing
  /// whole legs with it. `root_velocity` says what the ground velocity features measure
  /// (kFoot: InvalidArgument unless the skeleton has legs below the body root).
  explicit FeaturePipeline(const Skeleton& skeleton, int downsample = 1, int body_root = -1,
                           bool children_in_heading_frame = false,
                           RootVelocity root_velocity = RootVelocity::kRoot);
  /// Measures every joint rotation relative to its rotation in the first frame of `reference`
  /// (features = log(R_ref^T R)). Keeps exponential maps far from angle pi for skeletons whose
  /// bones rest rotated by ~180 degrees (e.g. legs modelled along +X), where the representation
  /// would otherwise flip between takes. Call before computing features.
  void set_reference(const Motion& reference);
  /// The body root a motion suggests: the first joint whose position channels move (e.g. Hips
  /// below a motionless joint_Root), else the first with position channels, else the root.
  static int choose_body_root(const Motion& motion);

  const Skeleton& skeleton() const { return skeleton_; }
  int downsample_factor() const { return downsample_; }
  /// The joint whose world transform becomes the body-centred root.
  int body_root() const { return body_root_; }
  /// The body root's children's rotations are in the heading frame (see the constructor).
  bool children_in_heading_frame() const { return children_in_heading_frame_; }
  /// What the ground velocity features measure (see the constructor).
  RootVelocity root_velocity() const { return root_velocity_; }
  /// Dimensions before dropping constants, and their names ("Hips.forward", "LeftArm.ex", ...).
  std::int64_t raw_dim() const { return static_cast<std::int64_t>(names_.size()); }
  const std::vector<std::string>& raw_names() const { return names_; }

  /// Raw features (frames after downsampling x raw_dim) of one motion on this skeleton (throws
  /// InvalidArgument for another skeleton), and where its root started.
  std::vector<double> raw_features(const Motion& motion, RootOrigin* origin = nullptr) const;
  /// Where the root is `frames` frames later: the origin advanced by each of that many raw
  /// feature rows' heading change and velocity in turn (what to_motion integrates). With
  /// RootVelocity::kFoot it is the next anchor joint's place, which needs each row's pose.
  RootOrigin advance(const RootOrigin& origin, const double* raw_rows,
                     std::int64_t frames = 1) const;
  /// Raw features back to a motion (frames x raw_dim) starting at `origin`, at the downsampled
  /// frame time `frame_time`; `next`, when given, receives where the frame after the last starts
  /// (the origin advanced through every frame).
  Motion to_motion(const std::vector<double>& raw, std::int64_t frames, const RootOrigin& origin,
                   double frame_time, RootOrigin* next = nullptr) const;

  /// Fits the normalisation on the raw features of several motions: keeps the dimensions whose
  /// standard deviation exceeds 1e-6 (relative to their scale), with their mean and std, scaled
  /// as `scale` says (with kKinematic the divisor of each is its std over its weight).
  void fit(const std::vector<std::vector<double>>& raws, FeatureScale scale = FeatureScale::kUnit);
  /// How fit scaled the features (model files keep it; older files are kUnit).
  FeatureScale feature_scale() const { return scale_; }
  bool fitted() const { return !mean_.empty(); }
  /// Feature dimensions after dropping constants.
  std::int64_t dim() const { return static_cast<std::int64_t>(kept_.size()); }
  const std::vector<int>& kept() const { return kept_; }
  /// The feature dimensions (after dropping constants) of the body root's six: its velocity
  /// forward and lateral, height, heading change and tilt.
  std::vector<int> root_dims() const;
  /// Of those, the ones measured against gravity rather than from frame to frame: the height and
  /// the two tilt angles (a level the body can drift away from, where the other three are rates).
  std::vector<int> root_level_dims() const;
  /// The kept dimensions centred and scaled (float, frames x dim()): z-scores, times the
  /// kinematic weights when fitted so.
  std::vector<float> normalize(const std::vector<double>& raw) const;
  /// Back to raw features with the constants reinserted.
  std::vector<double> denormalize(const std::vector<float>& features) const;

  /// Normalisation and skeleton as text, for model files; and back.
  std::map<std::string, std::string> to_metadata() const;
  static FeaturePipeline from_metadata(const std::map<std::string, std::string>& metadata,
                                       const std::string& source);

 private:
  struct JointSlot {
    int joint;
    int rotation_dim = -1;           // first of 3 exp-map dims, -1 without rotation channels
    bool heading_frame = false;      // a child of the body root, measured in the heading frame
    std::vector<int> position_dims;  // one per position channel
  };
  Skeleton skeleton_;
  int downsample_ = 1;
  int body_root_ = 0;
  bool children_in_heading_frame_ = false;
  RootVelocity root_velocity_ = RootVelocity::kRoot;
  std::vector<int> anchors_;      // kFoot: the foot joints whose lowest moves the root
  std::vector<JointSlot> slots_;  // every joint with channels except the body root
  std::vector<std::array<double, 9>> reference_;  // per joint: rotation features are relative to it
  std::vector<std::string> names_;
  std::vector<int> kept_;
  std::vector<double> mean_, std_;  // over raw dims; std_ is the divisor (std / weight)
  FeatureScale scale_ = FeatureScale::kUnit;
  /// One raw row back to channels (`frame`, a one-frame motion on the skeleton) with the body
  /// root placed from `origin`; returns the origin of the next frame.
  RootOrigin place_frame(const double* row, const RootOrigin& origin, Motion& frame) const;
  /// Per kept dim, the RMS joint move of one std (std_ still the plain std), for kKinematic.
  std::vector<double> joint_moves(const std::vector<std::vector<double>>& raws) const;
};

/// The clip low-passed over time: each feature of the body-centred representation (a pipeline
/// on the clip's own skeleton and first frame: exponential maps, the root's velocity, height,
/// turn and tilt) convolved with a Gaussian of standard deviation `sigma_seconds` (mirrored at
/// the ends), then back to a clip that starts where this one does. 0 returns the clip as it is;
/// InvalidArgument for a negative or non-finite sigma, or one longer than the clip. What `crbm
/// train --smooth-data` does to each training take and `crbm data smooth` writes.
CRBM_API Motion smooth_motion(const Motion& motion, double sigma_seconds);
/// InvalidArgument unless `sigma_seconds` is finite and >= 0 (smooth_motion's first check, for
/// callers that check an option before reading any clip).
CRBM_API void check_smoothing_sigma(double sigma_seconds);

/// BVH -> float32 z-scored features -> BVH through a pipeline fitted on `motion` alone (what
/// `crbm data convert` does), downsampled by k. With `relative_error`, also the largest world
/// joint position error against the downsampled input, relative to the skeleton's height.
CRBM_API Motion round_trip(const Motion& motion, int k, double* relative_error = nullptr,
                           bool children_in_heading_frame = false,
                           RootVelocity root_velocity = RootVelocity::kRoot);

}  // namespace crbm
