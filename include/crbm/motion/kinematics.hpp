// Rotations (Euler angles in any order, exponential maps) and forward kinematics.
// BVH convention: a joint's rotation channels, in the order listed, compose as
// R = R_c1 * R_c2 * R_c3; a joint's world transform is parent_world * [R | t], where t is the
// joint's position channels where it has them and its OFFSET otherwise.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "crbm/export.hpp"
#include "crbm/motion/bvh.hpp"

namespace crbm {

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>;  // row-major

CRBM_API Mat3 mat_mul(const Mat3& a, const Mat3& b);
CRBM_API Mat3 transpose(const Mat3& a);
CRBM_API Vec3 mat_vec(const Mat3& a, const Vec3& v);
/// Rotation by `degrees` about axis 0 (X), 1 (Y) or 2 (Z).
CRBM_API Mat3 axis_rotation(int axis, double degrees);
/// R = R_axes[0](a0) R_axes[1](a1) ... for the given axes and angles in degrees.
CRBM_API Mat3 euler_to_matrix(const std::vector<int>& axes, const std::vector<double>& degrees);
/// Angles (degrees) with euler_to_matrix(axes, angles) == R, for 1, 2 or 3 distinct axes (with 2,
/// the rotation about the missing third axis is assumed to be zero).
CRBM_API std::vector<double> matrix_to_euler(const Mat3& r, const std::vector<int>& axes);
/// Exponential map (axis * angle in radians, angle in [0, pi]) of a rotation matrix.
CRBM_API Vec3 log_map(const Mat3& r);
/// Rotation matrix of an exponential map.
CRBM_API Mat3 exp_map(const Vec3& w);
/// The exponential map of the same rotation closest to `previous` (w or its 2 pi partner along
/// the same axis): keeps exponential maps continuous through angle pi.
CRBM_API Vec3 closest_exp_map(const Vec3& w, const Vec3& previous);

/// Local rotation and translation of every joint at one frame.
struct CRBM_API Pose {
  std::vector<Mat3> rotation;
  std::vector<Vec3> translation;
};
CRBM_API Pose local_pose(const Motion& motion, std::int64_t frame);
/// World rotations and positions of every joint (End Sites included) from a local pose.
CRBM_API void world_transforms(const Skeleton& skeleton, const Pose& local,
                               std::vector<Mat3>& rotation, std::vector<Vec3>& position);
/// World positions of every joint at every frame: frames x joints x 3.
CRBM_API std::vector<double> world_positions(const Motion& motion);
/// Per frame f >= 1, the largest distance any joint moved since frame f - 1, with positions taken
/// relative to joint `relative_to` (e.g. the body root, so that walking speed does not count; -1:
/// world positions). frames - 1 values, in the skeleton's length unit.
CRBM_API std::vector<double> largest_joint_steps(const Motion& motion, int relative_to = -1);

/// Where a clip's figure stands: the body (its root and every joint below it; a motionless joint
/// above the root, such as a scene root at the origin, is not part of the figure), the up axis
/// (the axis of the body's largest mean extent within a frame), its sign (+1 when `feet` lie at
/// lower coordinates along it than the root) and the standing height (that mean extent).
struct CRBM_API BodyFrame {
  int root = 0;
  int up_axis = 1;
  double up_sign = 1;
  double standing_height = 0;
  std::vector<bool> body;  ///< per joint
};
/// `positions` as world_positions(motion) returns them; `root` the body root's joint index.
CRBM_API BodyFrame body_frame(const Motion& motion, const std::vector<double>& positions, int root,
                              const std::vector<int>& feet);

}  // namespace crbm
