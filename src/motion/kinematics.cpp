#include "crbm/motion/kinematics.hpp"

#include <algorithm>
#include <cmath>

#include "crbm/error.hpp"

namespace crbm {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
}  // namespace

Mat3 mat_mul(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      c[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
  return c;
}

Mat3 transpose(const Mat3& a) { return {a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]}; }

Vec3 mat_vec(const Mat3& a, const Vec3& v) {
  return {a[0] * v[0] + a[1] * v[1] + a[2] * v[2], a[3] * v[0] + a[4] * v[1] + a[5] * v[2],
          a[6] * v[0] + a[7] * v[1] + a[8] * v[2]};
}

Mat3 axis_rotation(int axis, double degrees) {
  const double c = std::cos(degrees * kDeg), s = std::sin(degrees * kDeg);
  switch (axis) {
    case 0:
      return {1, 0, 0, 0, c, -s, 0, s, c};
    case 1:
      return {c, 0, s, 0, 1, 0, -s, 0, c};
    default:
      return {c, -s, 0, s, c, 0, 0, 0, 1};
  }
}

Mat3 euler_to_matrix(const std::vector<int>& axes, const std::vector<double>& degrees) {
  Mat3 r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (std::size_t i = 0; i < axes.size(); ++i) r = mat_mul(r, axis_rotation(axes[i], degrees[i]));
  return r;
}

std::vector<double> matrix_to_euler(const Mat3& r, const std::vector<int>& axes) {
  const auto R = [&](int a, int b) { return r[a * 3 + b]; };
  if (axes.size() == 1) {
    const int a = axes[0], j = (a + 1) % 3, k = (a + 2) % 3;
    return {std::atan2(R(k, j), R(j, j)) / kDeg};
  }
  std::vector<int> full = axes;
  if (full.size() == 2) full.push_back(3 - full[0] - full[1]);
  if (full.size() != 3) throw InvalidArgument("matrix_to_euler: need 1 to 3 axes");
  const int i = full[0], j = full[1], k = full[2];
  // Parity of the permutation (i, j, k): +1 for XYZ, YZX, ZXY.
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const double beta = std::asin(std::clamp(s * R(i, k), -1.0, 1.0));
  double alpha, gamma;
  if (std::fabs(s * R(i, k)) < 1 - 1e-12) {
    alpha = std::atan2(-s * R(j, k), R(k, k));
    gamma = std::atan2(-s * R(i, j), R(i, i));
  } else {  // gimbal lock: put everything into alpha
    gamma = 0;
    alpha = std::atan2(s * R(k, j), R(j, j));
  }
  std::vector<double> out = {alpha / kDeg, beta / kDeg, gamma / kDeg};
  out.resize(axes.size());
  return out;
}

Vec3 log_map(const Mat3& r) {
  const double tr = std::clamp((r[0] + r[4] + r[8] - 1) / 2, -1.0, 1.0);
  const double angle = std::acos(tr);
  const Vec3 v = {r[7] - r[5], r[2] - r[6], r[3] - r[1]};
  if (angle < 1e-9) return {v[0] / 2, v[1] / 2, v[2] / 2};
  if (kPi - angle < 1e-6) {
    // Near pi: axis from the diagonal of (R + I) / 2 = a a^T.
    Vec3 a;
    const int k = r[0] >= r[4] && r[0] >= r[8] ? 0 : (r[4] >= r[8] ? 1 : 2);
    a[k] = std::sqrt(std::max(0.0, (r[k * 4] + 1) / 2));
    for (int m = 0; m < 3; ++m) {
      if (m != k) a[m] = (r[k * 3 + m] + r[m * 3 + k]) / (4 * a[k]);
    }
    // Pick the sign that agrees with the (small) antisymmetric part.
    if (a[0] * v[0] + a[1] * v[1] + a[2] * v[2] < 0) a = {-a[0], -a[1], -a[2]};
    const double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    return {a[0] / n * angle, a[1] / n * angle, a[2] / n * angle};
  }
  const double f = angle / (2 * std::sin(angle));
  return {v[0] * f, v[1] * f, v[2] * f};
}

Mat3 exp_map(const Vec3& w) {
  const double angle = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  if (angle < 1e-12) return {1, -w[2], w[1], w[2], 1, -w[0], -w[1], w[0], 1};
  const double x = w[0] / angle, y = w[1] / angle, z = w[2] / angle;
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  return {t * x * x + c,     t * x * y - s * z, t * x * z + s * y, t * x * y + s * z, t * y * y + c,
          t * y * z - s * x, t * x * z - s * y, t * y * z + s * x, t * z * z + c};
}

Vec3 closest_exp_map(const Vec3& w, const Vec3& previous) {
  const double angle = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  if (angle < 1e-9) return w;
  Vec3 best = w;
  double best_d = 1e300;
  for (int k = -1; k <= 1; ++k) {  // angle + 2 pi k along the same axis
    const double f = (angle + 2 * kPi * k) / angle;
    const Vec3 c = {w[0] * f, w[1] * f, w[2] * f};
    const double d = (c[0] - previous[0]) * (c[0] - previous[0]) +
                     (c[1] - previous[1]) * (c[1] - previous[1]) +
                     (c[2] - previous[2]) * (c[2] - previous[2]);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

Pose local_pose(const Motion& m, std::int64_t frame) {
  const auto& js = m.skeleton.joints;
  Pose p;
  p.rotation.resize(js.size());
  p.translation.resize(js.size());
  for (std::size_t j = 0; j < js.size(); ++j) {
    Vec3 t = js[j].offset;
    std::vector<int> axes;
    std::vector<double> angles;
    for (std::size_t c = 0; c < js[j].channels.size(); ++c) {
      const Channel ch = js[j].channels[c];
      const double v = m.value(frame, js[j].first_channel + static_cast<int>(c));
      if (is_rotation(ch)) {
        axes.push_back(channel_axis(ch));
        angles.push_back(v);
      } else {
        t[static_cast<std::size_t>(channel_axis(ch))] = v;
      }
    }
    p.rotation[j] = euler_to_matrix(axes, angles);
    p.translation[j] = t;
  }
  return p;
}

void world_transforms(const Skeleton& sk, const Pose& local, std::vector<Mat3>& rotation,
                      std::vector<Vec3>& position) {
  const auto& js = sk.joints;
  rotation.resize(js.size());
  position.resize(js.size());
  for (std::size_t j = 0; j < js.size(); ++j) {
    if (js[j].parent < 0) {
      rotation[j] = local.rotation[j];
      position[j] = local.translation[j];
    } else {
      const auto p = static_cast<std::size_t>(js[j].parent);
      rotation[j] = mat_mul(rotation[p], local.rotation[j]);
      const Vec3 t = mat_vec(rotation[p], local.translation[j]);
      position[j] = {position[p][0] + t[0], position[p][1] + t[1], position[p][2] + t[2]};
    }
  }
}

std::vector<double> world_positions(const Motion& m) {
  const std::size_t nj = m.skeleton.joints.size();
  std::vector<double> out(static_cast<std::size_t>(m.frames) * nj * 3);
  std::vector<Mat3> rot;
  std::vector<Vec3> pos;
  for (std::int64_t f = 0; f < m.frames; ++f) {
    world_transforms(m.skeleton, local_pose(m, f), rot, pos);
    for (std::size_t j = 0; j < nj; ++j)
      for (int k = 0; k < 3; ++k)
        out[(static_cast<std::size_t>(f) * nj + j) * 3 + static_cast<std::size_t>(k)] =
            pos[j][static_cast<std::size_t>(k)];
  }
  return out;
}

std::vector<double> largest_joint_steps(const Motion& motion, int relative_to) {
  const auto w = world_positions(motion);
  const std::size_t nj = motion.skeleton.joints.size();
  if (relative_to >= static_cast<int>(nj)) {
    throw InvalidArgument("largest_joint_steps: joint " + std::to_string(relative_to) + " of " +
                          std::to_string(nj));
  }
  const auto at = [&](std::int64_t f, std::size_t j, int k) {
    const std::size_t base = static_cast<std::size_t>(f) * nj;
    const double rel =
        relative_to < 0
            ? 0.0
            : w[(base + static_cast<std::size_t>(relative_to)) * 3 + static_cast<std::size_t>(k)];
    return w[(base + j) * 3 + static_cast<std::size_t>(k)] - rel;
  };
  std::vector<double> out;
  for (std::int64_t f = 1; f < motion.frames; ++f) {
    double worst = 0;
    for (std::size_t j = 0; j < nj; ++j) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k)
        d2 += (at(f, j, k) - at(f - 1, j, k)) * (at(f, j, k) - at(f - 1, j, k));
      worst = std::max(worst, d2);
    }
    out.push_back(std::sqrt(worst));
  }
  return out;
}

BodyFrame body_frame(const Motion& motion, const std::vector<double>& positions, int root,
                     const std::vector<int>& feet) {
  const std::size_t nj = motion.skeleton.joints.size();
  if (root < 0 || static_cast<std::size_t>(root) >= nj ||
      positions.size() != static_cast<std::size_t>(motion.frames) * nj * 3) {
    throw InvalidArgument("body_frame: positions or root do not match the clip");
  }
  const auto at = [&](std::int64_t f, std::size_t j, int k) {
    return positions[(static_cast<std::size_t>(f) * nj + j) * 3 + static_cast<std::size_t>(k)];
  };
  BodyFrame b;
  b.root = root;
  b.body.assign(nj, false);
  for (std::size_t j = 0; j < nj; ++j) {
    const int parent = motion.skeleton.joints[j].parent;
    b.body[j] =
        static_cast<int>(j) == root || (parent >= 0 && b.body[static_cast<std::size_t>(parent)]);
  }
  double extent[3] = {0, 0, 0};
  for (std::int64_t f = 0; f < motion.frames; ++f) {
    for (int k = 0; k < 3; ++k) {
      double lo = 1e300, hi = -1e300;
      for (std::size_t j = 0; j < nj; ++j) {
        if (!b.body[j]) continue;
        lo = std::min(lo, at(f, j, k));
        hi = std::max(hi, at(f, j, k));
      }
      extent[k] += (hi - lo) / static_cast<double>(std::max<std::int64_t>(1, motion.frames));
    }
  }
  b.up_axis = static_cast<int>(std::max_element(extent, extent + 3) - extent);
  b.standing_height = extent[b.up_axis];
  double feet_below = 0;
  for (std::int64_t f = 0; f < motion.frames; ++f)
    for (int foot : feet)
      feet_below += at(f, static_cast<std::size_t>(root), b.up_axis) -
                    at(f, static_cast<std::size_t>(foot), b.up_axis);
  b.up_sign = feet_below >= 0 ? 1.0 : -1.0;
  return b;
}

}  // namespace crbm
