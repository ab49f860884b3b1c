#include "crbm/motion/features.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/motion/foot_cleanup.hpp"
#include "crbm/motion/kinematics.hpp"

namespace crbm {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kRootFeatures = 6;  // the first raw dimensions: forward, lateral, height, turn, tilt

double wrap(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}

// Heading: the twist about +Y of a world rotation (swing-twist decomposition).
double heading_of(const Mat3& r) {
  // Quaternion (w, y) components of r.
  const double w = std::sqrt(std::max(0.0, 1 + r[0] + r[4] + r[8])) / 2;
  double y;
  if (w > 1e-6) {
    y = (r[2] - r[6]) / (4 * w);
  } else {  // 180 degree rotation
    y = std::sqrt(std::max(0.0, 1 - r[0] + r[4] - r[8])) / 2;
  }
  return 2 * std::atan2(y, w);
}

// The body root's tilt: its world rotation without the heading, as an exponential map (its
// component about +Y is zero); the features keep the other two.
Vec3 tilt_of(const Mat3& root_world) {
  return log_map(mat_mul(axis_rotation(1, -heading_of(root_world) * 180 / kPi), root_world));
}

// The next frame's origin: ground point (x, z) of the frame at `o` moved by the row's velocity,
// Ry(theta) * (forward, 0, lateral) (the inverse of raw_features'), and the heading turned.
RootOrigin moved(const RootOrigin& o, double x, double z, const double* row) {
  const double cs = std::cos(o.heading), sn = std::sin(o.heading);
  return {o.heading + row[3], x + cs * row[0] + sn * row[1], z - sn * row[0] + cs * row[1]};
}

// The tilt rotation from its two features, as to_motion rebuilds it.
Mat3 tilt_rotation(double x, double z) { return exp_map({x, 0.0, z}); }

bool same_skeleton(const Skeleton& a, const Skeleton& b) {
  if (a.joints.size() != b.joints.size()) return false;
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    if (a.joints[i].name != b.joints[i].name || a.joints[i].channels != b.joints[i].channels ||
        a.joints[i].parent != b.joints[i].parent) {
      return false;
    }
  }
  return true;
}

std::vector<int> rotation_axes(const Joint& j) {
  std::vector<int> axes;
  for (Channel c : j.channels) {
    if (is_rotation(c)) axes.push_back(channel_axis(c));
  }
  return axes;
}

}  // namespace

Motion downsample(const Motion& m, int k) {
  if (k < 1) throw InvalidArgument("downsample factor must be >= 1, got " + std::to_string(k));
  Motion out;
  out.skeleton = m.skeleton;
  out.frame_time = m.frame_time * k;
  const int c = m.skeleton.channel_count;
  for (std::int64_t f = 0; f < m.frames; f += k) {
    out.values.insert(out.values.end(), m.values.begin() + f * c, m.values.begin() + (f + 1) * c);
    ++out.frames;
  }
  return out;
}

int FeaturePipeline::choose_body_root(const Motion& m) {
  int first_with_position = -1;
  for (std::size_t j = 0; j < m.skeleton.joints.size(); ++j) {
    const Joint& joint = m.skeleton.joints[j];
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      if (is_rotation(joint.channels[c])) continue;
      if (first_with_position < 0) first_with_position = static_cast<int>(j);
      const int ch = joint.first_channel + static_cast<int>(c);
      double lo = 1e300, hi = -1e300;
      for (std::int64_t f = 0; f < m.frames; ++f) {
        lo = std::min(lo, m.value(f, ch));
        hi = std::max(hi, m.value(f, ch));
      }
      if (m.frames > 0 && hi - lo > 1e-6) return static_cast<int>(j);
    }
  }
  return first_with_position < 0 ? 0 : first_with_position;
}

FeaturePipeline::FeaturePipeline(const Skeleton& skeleton, int downsample, int body_root,
                                 bool children_in_heading_frame, RootVelocity root_velocity)
    : skeleton_(skeleton),
      downsample_(downsample),
      children_in_heading_frame_(children_in_heading_frame),
      root_velocity_(root_velocity) {
  if (downsample < 1) throw InvalidArgument("downsample factor must be >= 1");
  if (skeleton.joints.empty()) throw InvalidArgument("FeaturePipeline: empty skeleton");
  if (body_root >= static_cast<int>(skeleton.joints.size()) ||
      (body_root >= 0 && skeleton.joints[static_cast<std::size_t>(body_root)].end_site)) {
    throw InvalidArgument("FeaturePipeline: body root " + std::to_string(body_root) +
                          " is not a joint");
  }
  body_root_ = 0;
  for (std::size_t j = 0; body_root < 0 && j < skeleton.joints.size(); ++j) {
    bool has_position = false;
    for (Channel c : skeleton.joints[j].channels) has_position = has_position || !is_rotation(c);
    if (has_position) {
      body_root_ = static_cast<int>(j);
      break;
    }
  }
  if (body_root >= 0) body_root_ = body_root;
  if (root_velocity_ == RootVelocity::kFoot) {
    std::vector<CleanedLeg> legs;
    try {
      legs = cleanup_legs(skeleton);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(std::string("the feet's ground velocity needs legs: ") + e.what());
    }
    const auto below_root = [&](int j) {
      for (; j >= 0; j = skeleton.joints[static_cast<std::size_t>(j)].parent)
        if (j == body_root_) return true;
      return false;
    };
    for (const CleanedLeg& leg : legs) {
      for (int j : {leg.ankle, leg.toe, leg.tip}) {
        if (j < 0) continue;
        if (!below_root(j)) {
          throw InvalidArgument("the feet's ground velocity needs feet below the body root '" +
                                skeleton.joints[static_cast<std::size_t>(body_root_)].name +
                                "': '" + skeleton.joints[static_cast<std::size_t>(j)].name +
                                "' is not");
        }
        anchors_.push_back(j);
      }
    }
  }
  reference_.assign(skeleton.joints.size(), Mat3{1, 0, 0, 0, 1, 0, 0, 0, 1});
  const std::string& root = skeleton.joints[static_cast<std::size_t>(body_root_)].name;
  for (const char* n : {".forward", ".lateral", ".height", ".turn", ".tilt_x", ".tilt_z"}) {
    names_.push_back(root + n);
  }
  for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
    const Joint& joint = skeleton.joints[j];
    if (static_cast<int>(j) == body_root_ || joint.channels.empty()) continue;
    JointSlot slot;
    slot.joint = static_cast<int>(j);
    slot.heading_frame = children_in_heading_frame && joint.parent == body_root_;
    if (!rotation_axes(joint).empty()) {
      slot.rotation_dim = static_cast<int>(names_.size());
      for (const char* n : {".ex", ".ey", ".ez"}) names_.push_back(joint.name + n);
    }
    for (Channel c : joint.channels) {
      if (!is_rotation(c)) {
        slot.position_dims.push_back(static_cast<int>(names_.size()));
        names_.push_back(joint.name + "." + channel_name(c));
      }
    }
    slots_.push_back(slot);
  }
}

std::vector<int> FeaturePipeline::root_dims() const {
  std::vector<int> dims;  // the root's six come first among the raw dimensions
  for (std::size_t i = 0; i < kept_.size(); ++i)
    if (kept_[i] < kRootFeatures) dims.push_back(static_cast<int>(i));
  return dims;
}

std::vector<int> FeaturePipeline::root_level_dims() const {
  std::vector<int> dims;  // raw 2 (height), 4 and 5 (tilt)
  for (std::size_t i = 0; i < kept_.size(); ++i)
    if (kept_[i] == 2 || kept_[i] == 4 || kept_[i] == 5) dims.push_back(static_cast<int>(i));
  return dims;
}

void FeaturePipeline::set_reference(const Motion& m) {
  if (!same_skeleton(m.skeleton, skeleton_))
    throw InvalidArgument("set_reference: another skeleton");
  if (m.frames < 1) throw InvalidArgument("set_reference: the motion has no frame");
  const Pose pose = local_pose(m, 0);
  std::vector<Mat3> wrot;
  std::vector<Vec3> wpos;
  world_transforms(m.skeleton, pose, wrot, wpos);
  const Vec3 t = tilt_of(wrot[static_cast<std::size_t>(body_root_)]);
  const Mat3 tilt = tilt_rotation(t[0], t[2]);
  for (const JointSlot& slot : slots_) {
    if (slot.rotation_dim >= 0) {
      const Mat3& r = pose.rotation[static_cast<std::size_t>(slot.joint)];
      reference_[static_cast<std::size_t>(slot.joint)] = slot.heading_frame ? mat_mul(tilt, r) : r;
    }
  }
}

std::vector<double> FeaturePipeline::raw_features(const Motion& input, RootOrigin* origin) const {
  if (!same_skeleton(input.skeleton, skeleton_)) {
    throw InvalidArgument(
        "the motion's skeleton differs from the pipeline's (joints, names or channels)");
  }
  const Motion m = downsample(input, downsample_);
  const std::int64_t n = m.frames, d = raw_dim();
  std::vector<double> raw(static_cast<std::size_t>(n * d), 0.0);
  if (n == 0) return raw;
  const auto b = static_cast<std::size_t>(body_root_);
  std::vector<double> heading(static_cast<std::size_t>(n));
  std::vector<Vec3> position(static_cast<std::size_t>(n));
  // kFoot: per frame, every anchor's world position, and the lowest anchor.
  std::vector<std::vector<Vec3>> feet(
      root_velocity_ == RootVelocity::kFoot ? static_cast<std::size_t>(n) : std::size_t{0});
  std::vector<std::size_t> lowest(feet.size(), 0);
  std::vector<Vec3> previous_exp(slots_.size(), Vec3{0, 0, 0});
  std::vector<Mat3> wrot;
  std::vector<Vec3> wpos;
  for (std::int64_t f = 0; f < n; ++f) {
    const Pose pose = local_pose(m, f);
    world_transforms(m.skeleton, pose, wrot, wpos);
    double* row = raw.data() + f * d;
    const double th = heading_of(wrot[b]);
    heading[static_cast<std::size_t>(f)] = th;
    position[static_cast<std::size_t>(f)] = wpos[b];
    if (!feet.empty()) {
      auto& at = feet[static_cast<std::size_t>(f)];
      for (int a : anchors_) at.push_back(wpos[static_cast<std::size_t>(a)]);
      auto& low = lowest[static_cast<std::size_t>(f)];
      for (std::size_t a = 1; a < at.size(); ++a)
        if (at[a][1] < at[low][1]) low = a;
    }
    const Vec3 tilt = tilt_of(wrot[b]);
    row[2] = wpos[b][1];
    row[4] = tilt[0];
    row[5] = tilt[2];
    const Mat3 tilt_r = tilt_rotation(tilt[0], tilt[2]);  // heading-frame children
    for (std::size_t s = 0; s < slots_.size(); ++s) {
      const JointSlot& slot = slots_[s];
      const auto j = static_cast<std::size_t>(slot.joint);
      if (slot.rotation_dim >= 0) {
        const Mat3 measured =
            slot.heading_frame ? mat_mul(tilt_r, pose.rotation[j]) : pose.rotation[j];
        const Vec3 r = log_map(mat_mul(transpose(reference_[j]), measured));
        const Vec3 w = f == 0 ? r : closest_exp_map(r, previous_exp[s]);
        previous_exp[s] = w;
        for (int k = 0; k < 3; ++k) row[slot.rotation_dim + k] = w[static_cast<std::size_t>(k)];
      }
      std::size_t p = 0;
      for (std::size_t c = 0; c < skeleton_.joints[j].channels.size(); ++c) {
        if (!is_rotation(skeleton_.joints[j].channels[c])) {
          row[slot.position_dims[p++]] =
              m.value(f, skeleton_.joints[j].first_channel + static_cast<int>(c));
        }
      }
    }
  }
  // Velocities in the heading frame and heading change; the last frame repeats the previous.
  for (std::int64_t f = 0; f < n; ++f) {
    const std::int64_t g = f + 1 < n ? f : f - 1;
    double* row = raw.data() + f * d;
    if (g < 0) continue;  // a single frame: no velocity
    const auto gi = static_cast<std::size_t>(g);
    // The body root's move, or that of frame g's lowest foot joint.
    const Vec3& from = feet.empty() ? position[gi] : feet[gi][lowest[gi]];
    const Vec3& to = feet.empty() ? position[gi + 1] : feet[gi + 1][lowest[gi]];
    const double dx = to[0] - from[0], dz = to[2] - from[2];
    const double c = std::cos(heading[gi]), s = std::sin(heading[gi]);
    // Ry(-theta) * (dx, 0, dz)
    row[0] = c * dx - s * dz;
    row[1] = s * dx + c * dz;
    row[3] = wrap(heading[gi + 1] - heading[gi]);
  }
  if (origin) *origin = {heading[0], position[0][0], position[0][2]};
  return raw;
}

Motion FeaturePipeline::to_motion(const std::vector<double>& raw, std::int64_t frames,
                                  const RootOrigin& origin, double frame_time,
                                  RootOrigin* next) const {
  const std::int64_t d = raw_dim();
  if (static_cast<std::int64_t>(raw.size()) != frames * d) {
    throw InvalidArgument("to_motion: need frames x " + std::to_string(d) + " raw features");
  }
  Motion m;
  m.skeleton = skeleton_;
  m.frames = frames;
  m.frame_time = frame_time;
  const int channels = skeleton_.channel_count;
  m.values.assign(static_cast<std::size_t>(frames * channels), 0.0);
  Motion frame;
  frame.skeleton = skeleton_;
  frame.frames = 1;
  frame.frame_time = frame_time;
  frame.values.assign(static_cast<std::size_t>(channels), 0.0);
  RootOrigin at = origin;
  std::vector<double> previous_euler(static_cast<std::size_t>(channels), 0.0);
  std::vector<bool> rotation_channel(static_cast<std::size_t>(channels), false);
  for (const auto& j : skeleton_.joints) {
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      rotation_channel[static_cast<std::size_t>(j.first_channel) + c] = is_rotation(j.channels[c]);
    }
  }
  for (std::int64_t f = 0; f < frames; ++f) {
    at = place_frame(raw.data() + f * d, at, frame);
    double* out = m.values.data() + f * channels;
    std::copy(frame.values.begin(), frame.values.end(), out);
    // Keep Euler angles continuous over time (+- 360 degrees).
    for (int c = 0; c < channels; ++c) {
      double& prev = previous_euler[static_cast<std::size_t>(c)];
      if (f > 0 && rotation_channel[static_cast<std::size_t>(c)]) {
        while (out[c] - prev > 180) out[c] -= 360;
        while (out[c] - prev < -180) out[c] += 360;
      }
      prev = out[c];
    }
  }
  if (next) *next = at;
  return m;
}

RootOrigin FeaturePipeline::place_frame(const double* row, const RootOrigin& o,
                                        Motion& frame) const {
  double* out = frame.values.data();
  const auto b = static_cast<std::size_t>(body_root_);
  const Mat3 tilt_r = tilt_rotation(row[4], row[5]);
  // Joints other than the body root: rotations and positions straight back.
  for (const JointSlot& slot : slots_) {
    const Joint& joint = skeleton_.joints[static_cast<std::size_t>(slot.joint)];
    std::vector<double> angles;
    if (slot.rotation_dim >= 0) {
      const Mat3 r =
          exp_map({row[slot.rotation_dim], row[slot.rotation_dim + 1], row[slot.rotation_dim + 2]});
      Mat3 local = mat_mul(reference_[static_cast<std::size_t>(slot.joint)], r);
      if (slot.heading_frame) local = mat_mul(transpose(tilt_r), local);
      angles = matrix_to_euler(local, rotation_axes(joint));
    }
    std::size_t r = 0, p = 0;
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      out[joint.first_channel + static_cast<int>(c)] =
          is_rotation(joint.channels[c]) ? angles[r++] : row[slot.position_dims[p++]];
    }
  }
  // The body root: world transform from the trajectory, then local to its parent.
  const Mat3 world_r = mat_mul(axis_rotation(1, o.heading * 180 / kPi), tilt_r);
  const Joint& root = skeleton_.joints[b];
  Mat3 parent_r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  Vec3 parent_p = {0, 0, 0};
  std::vector<Mat3> wr;
  std::vector<Vec3> wp;
  if (root.parent >= 0) {  // the ancestors' channels are filled above
    world_transforms(skeleton_, local_pose(frame, 0), wr, wp);
    parent_r = wr[static_cast<std::size_t>(root.parent)];
    parent_p = wp[static_cast<std::size_t>(root.parent)];
  }
  const auto set_root = [&](double x, double z) {
    const Mat3 local_r = mat_mul(transpose(parent_r), world_r);
    const Vec3 local_p =
        mat_vec(transpose(parent_r), {x - parent_p[0], row[2] - parent_p[1], z - parent_p[2]});
    const std::vector<double> angles = matrix_to_euler(local_r, rotation_axes(root));
    std::size_t r = 0;
    for (std::size_t c = 0; c < root.channels.size(); ++c) {
      const Channel ch = root.channels[c];
      out[root.first_channel + static_cast<int>(c)] =
          is_rotation(ch) ? angles[r++] : local_p[static_cast<std::size_t>(channel_axis(ch))];
    }
  };
  if (root_velocity_ == RootVelocity::kRoot) {
    set_root(o.x, o.z);
    return moved(o, o.x, o.z, row);
  }
  // kFoot: the root where it puts the origin's anchor joint at (x, z) (the body root itself
  // at the start of a trajectory given by the root), then the next anchor: this frame's lowest
  // foot joint moved by the row's velocity.
  set_root(0, 0);
  world_transforms(skeleton_, local_pose(frame, 0), wr, wp);
  double x = o.x, z = o.z;
  if (o.anchor >= 0) {
    const Vec3& a = wp[static_cast<std::size_t>(o.anchor)];
    x -= a[0] - wp[b][0];
    z -= a[2] - wp[b][2];
  }
  set_root(x, z);
  std::size_t low = 0;
  for (std::size_t a = 1; a < anchors_.size(); ++a) {
    if (wp[static_cast<std::size_t>(anchors_[a])][1] <
        wp[static_cast<std::size_t>(anchors_[low])][1])
      low = a;
  }
  const Vec3& foot = wp[static_cast<std::size_t>(anchors_[low])];
  RootOrigin next = moved(o, foot[0] - wp[b][0] + x, foot[2] - wp[b][2] + z, row);
  next.anchor = anchors_[low];
  return next;
}

RootOrigin FeaturePipeline::advance(const RootOrigin& o, const double* rows,
                                    std::int64_t frames) const {
  RootOrigin at = o;
  const std::int64_t d = raw_dim();
  if (root_velocity_ == RootVelocity::kRoot) {
    for (std::int64_t f = 0; f < frames; ++f) at = moved(at, at.x, at.z, rows + f * d);
    return at;
  }
  Motion frame;  // one frame on the skeleton, reused: place_frame needs each row's pose
  frame.skeleton = skeleton_;
  frame.frames = 1;
  frame.values.assign(static_cast<std::size_t>(skeleton_.channel_count), 0.0);
  for (std::int64_t f = 0; f < frames; ++f) at = place_frame(rows + f * d, at, frame);
  return at;
}

std::string root_velocity_name(RootVelocity velocity) {
  return velocity == RootVelocity::kFoot ? "foot" : "root";
}

RootVelocity parse_root_velocity(const std::string& name) {
  if (name == "root") return RootVelocity::kRoot;
  if (name == "foot") return RootVelocity::kFoot;
  throw InvalidArgument("the root velocity is '" + name.substr(0, 30) +
                        "', not one of: root, foot");
}

std::string feature_scale_name(FeatureScale scale) {
  return scale == FeatureScale::kKinematic ? "kinematic" : "unit";
}

FeatureScale parse_feature_scale(const std::string& name) {
  if (name == "unit") return FeatureScale::kUnit;
  if (name == "kinematic") return FeatureScale::kKinematic;
  throw InvalidArgument("the feature scale is '" + name.substr(0, 30) +
                        "', not one of: unit, kinematic");
}

std::vector<double> FeaturePipeline::joint_moves(
    const std::vector<std::vector<double>>& raws) const {
  const std::int64_t d = raw_dim();
  const auto joints = static_cast<std::int64_t>(skeleton_.joints.size());
  std::vector<double> sum(kept_.size(), 0.0);
  double samples = 0;
  for (const auto& r : raws) {
    const std::int64_t frames = static_cast<std::int64_t>(r.size()) / d;
    for (std::int64_t t = 1; t < frames; t += 10) {
      // Frames t - 1 and t as a clip: a pose feature moves frame t's pose, a velocity (a move
      // to the next frame) frame t's place.
      const std::vector<double> pair(r.begin() + (t - 1) * d, r.begin() + (t + 1) * d);
      const auto base = world_positions(to_motion(pair, 2, RootOrigin{}, 1.0));
      for (std::size_t i = 0; i < kept_.size(); ++i) {
        const auto k = static_cast<std::size_t>(kept_[i]);
        std::vector<double> moved = pair;
        moved[k] += std_[k];
        moved[static_cast<std::size_t>(d) + k] += std_[k];
        const auto p = world_positions(to_motion(moved, 2, RootOrigin{}, 1.0));
        double s = 0;
        for (std::int64_t e = joints * 3; e < joints * 6; ++e) {
          const double diff = p[static_cast<std::size_t>(e)] - base[static_cast<std::size_t>(e)];
          s += diff * diff;
        }
        sum[i] += s / static_cast<double>(joints);
      }
      samples += 1;
    }
  }
  for (double& v : sum) v = samples > 0 ? std::sqrt(v / samples) : 0.0;
  return sum;
}

void FeaturePipeline::fit(const std::vector<std::vector<double>>& raws, FeatureScale scale) {
  const std::int64_t d = raw_dim();
  std::vector<double> sum(static_cast<std::size_t>(d), 0.0), sq(static_cast<std::size_t>(d), 0.0);
  double count = 0;
  for (const auto& r : raws) {
    if (static_cast<std::int64_t>(r.size()) % d != 0)
      throw InvalidArgument("fit: raw features of the wrong width");
    for (std::size_t i = 0; i < r.size(); ++i) sum[i % static_cast<std::size_t>(d)] += r[i];
    count += double(r.size()) / double(d);
  }
  if (count < 2) throw InvalidArgument("fit: need at least two frames");
  mean_.assign(static_cast<std::size_t>(d), 0.0);
  for (std::int64_t k = 0; k < d; ++k)
    mean_[static_cast<std::size_t>(k)] = sum[static_cast<std::size_t>(k)] / count;
  for (const auto& r : raws) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      const double e = r[i] - mean_[i % static_cast<std::size_t>(d)];
      sq[i % static_cast<std::size_t>(d)] += e * e;
    }
  }
  std_.assign(static_cast<std::size_t>(d), 1.0);
  kept_.clear();
  for (std::int64_t k = 0; k < d; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const double sd = std::sqrt(sq[ks] / (count - 1));
    if (sd > 1e-6 * std::max(1.0, std::fabs(mean_[ks]))) {
      std_[ks] = sd;
      kept_.push_back(static_cast<int>(k));
    }
  }
  if (kept_.empty()) throw InvalidArgument("fit: every feature is constant");
  scale_ = scale;
  if (scale != FeatureScale::kKinematic) return;
  std::vector<double> w = joint_moves(raws);
  const auto rms = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return std::sqrt(s / static_cast<double>(v.size()));
  };
  const double r = rms(w);
  if (!(r > 0)) return;  // nothing moves the body (no two frames): unit weights
  for (double& x : w) x = std::max(x / r, 0.25);
  const double r2 = rms(w);
  for (std::size_t i = 0; i < kept_.size(); ++i)
    std_[static_cast<std::size_t>(kept_[i])] /= w[i] / r2;
}

std::vector<float> FeaturePipeline::normalize(const std::vector<double>& raw) const {
  if (!fitted()) throw InvalidArgument("normalize: the pipeline is not fitted");
  const std::int64_t d = raw_dim(), frames = static_cast<std::int64_t>(raw.size()) / d;
  std::vector<float> out;
  out.reserve(static_cast<std::size_t>(frames) * kept_.size());
  for (std::int64_t f = 0; f < frames; ++f) {
    for (int k : kept_) {
      const auto ks = static_cast<std::size_t>(k);
      out.push_back(
          static_cast<float>((raw[static_cast<std::size_t>(f * d) + ks] - mean_[ks]) / std_[ks]));
    }
  }
  return out;
}

std::vector<double> FeaturePipeline::denormalize(const std::vector<float>& features) const {
  if (!fitted()) throw InvalidArgument("denormalize: the pipeline is not fitted");
  const std::int64_t d = raw_dim(), kd = dim(),
                     frames = static_cast<std::int64_t>(features.size()) / kd;
  std::vector<double> raw(static_cast<std::size_t>(frames * d));
  for (std::int64_t f = 0; f < frames; ++f) {
    for (std::int64_t k = 0; k < d; ++k)
      raw[static_cast<std::size_t>(f * d + k)] = mean_[static_cast<std::size_t>(k)];
    for (std::int64_t i = 0; i < kd; ++i) {
      const auto k = static_cast<std::size_t>(kept_[static_cast<std::size_t>(i)]);
      raw[static_cast<std::size_t>(f * d) + k] =
          mean_[k] + std_[k] * features[static_cast<std::size_t>(f * kd + i)];
    }
  }
  return raw;
}

std::map<std::string, std::string> FeaturePipeline::to_metadata() const {
  std::map<std::string, std::string> md;
  Motion empty;
  empty.skeleton = skeleton_;
  empty.frames = 0;
  std::string bvh = format_bvh(empty, 17);
  md["crbm.skeleton.bvh"] = bvh;
  md["crbm.features.downsample"] = std::to_string(downsample_);
  md["crbm.features.body_root"] = skeleton_.joints[static_cast<std::size_t>(body_root_)].name;
  if (children_in_heading_frame_) md["crbm.features.root_children"] = "heading";
  if (root_velocity_ != RootVelocity::kRoot)
    md["crbm.features.root_velocity"] = root_velocity_name(root_velocity_);
  if (scale_ != FeatureScale::kUnit) md["crbm.features.scale"] = feature_scale_name(scale_);
  std::ostringstream kept, mean, sd;
  kept.precision(17);
  mean.precision(17);
  sd.precision(17);
  for (std::size_t i = 0; i < kept_.size(); ++i) kept << (i ? "," : "") << kept_[i];
  for (std::size_t i = 0; i < mean_.size(); ++i) {
    mean << (i ? "," : "") << mean_[i];
    sd << (i ? "," : "") << std_[i];
  }
  md["crbm.features.kept"] = kept.str();
  std::ostringstream ref;
  ref.precision(17);
  for (std::size_t j = 0; j < reference_.size(); ++j)
    for (int k = 0; k < 9; ++k)
      ref << (j || k ? "," : "") << reference_[j][static_cast<std::size_t>(k)];
  md["crbm.features.reference"] = ref.str();
  md["crbm.features.mean"] = mean.str();
  md["crbm.features.std"] = sd.str();
  return md;
}

FeaturePipeline FeaturePipeline::from_metadata(const std::map<std::string, std::string>& md,
                                               const std::string& source) {
  const auto get = [&](const char* key) -> const std::string& {
    const auto it = md.find(key);
    if (it == md.end()) throw FormatError(std::string("missing metadata ") + key, source, 0);
    return it->second;
  };
  const Motion skel = parse_bvh(get("crbm.skeleton.bvh"), source + " (crbm.skeleton.bvh)");
  int k = 0;
  try {
    k = std::stoi(get("crbm.features.downsample"));
  } catch (const std::exception&) {
    throw FormatError("crbm.features.downsample is not a number", source, 0);
  }
  if (k < 1) throw FormatError("crbm.features.downsample must be >= 1", source, 0);
  const int root = skel.skeleton.find(get("crbm.features.body_root"));
  if (root < 0)
    throw FormatError("crbm.features.body_root names no joint of the skeleton", source, 0);
  bool heading = false;
  if (const auto it = md.find("crbm.features.root_children"); it != md.end()) {
    if (it->second != "heading" && it->second != "local")
      throw FormatError(
          "crbm.features.root_children is '" + it->second.substr(0, 30) + "', not local or heading",
          source, 0);
    heading = it->second == "heading";
  }
  RootVelocity velocity = RootVelocity::kRoot;
  if (const auto it = md.find("crbm.features.root_velocity"); it != md.end()) {
    try {
      velocity = parse_root_velocity(it->second);
    } catch (const InvalidArgument& e) {
      throw FormatError(std::string("crbm.features.root_velocity: ") + e.what(), source, 0);
    }
  }
  FeaturePipeline p = [&] {
    try {
      return FeaturePipeline(skel.skeleton, k, root, heading, velocity);
    } catch (const InvalidArgument& e) {
      throw FormatError(e.what(), source, 0);
    }
  }();
  if (const auto it = md.find("crbm.features.scale"); it != md.end()) {
    try {
      p.scale_ = parse_feature_scale(it->second);
    } catch (const InvalidArgument& e) {
      throw FormatError(std::string("crbm.features.scale: ") + e.what(), source, 0);
    }
  }
  const auto numbers = [&](const char* key) {
    std::vector<double> out;
    std::stringstream in(get(key));
    std::string item;
    while (std::getline(in, item, ',')) {
      try {
        std::size_t used = 0;
        out.push_back(std::stod(item, &used));
        if (used != item.size()) throw std::invalid_argument(item);
      } catch (const std::exception&) {
        throw FormatError(std::string(key) + " holds '" + item.substr(0, 30) + "', not a number",
                          source, 0);
      }
    }
    return out;
  };
  const auto ref = numbers("crbm.features.reference");
  if (ref.size() != p.reference_.size() * 9) {
    throw FormatError("crbm.features.reference does not hold 9 numbers per joint", source, 0);
  }
  for (std::size_t j = 0; j < p.reference_.size(); ++j)
    for (std::size_t e = 0; e < 9; ++e) p.reference_[j][e] = ref[j * 9 + e];
  p.mean_ = numbers("crbm.features.mean");
  p.std_ = numbers("crbm.features.std");
  for (double v : numbers("crbm.features.kept")) p.kept_.push_back(static_cast<int>(v));
  if (static_cast<std::int64_t>(p.mean_.size()) != p.raw_dim() || p.std_.size() != p.mean_.size()) {
    throw FormatError("the normalisation does not match the skeleton's " +
                          std::to_string(p.raw_dim()) + " features",
                      source, 0);
  }
  for (std::size_t i = 0; i < p.kept_.size(); ++i) {
    const int k2 = p.kept_[i];
    if (k2 < 0 || k2 >= p.raw_dim() || (i && k2 <= p.kept_[i - 1]) ||
        !(p.std_[static_cast<std::size_t>(k2)] > 0)) {
      throw FormatError("crbm.features.kept is not an increasing list of feature indices", source,
                        0);
    }
  }
  if (p.kept_.empty()) throw FormatError("crbm.features.kept is empty", source, 0);
  return p;
}

void check_smoothing_sigma(double sigma_seconds) {
  if (!std::isfinite(sigma_seconds) || sigma_seconds < 0) {
    std::ostringstream msg;
    msg << "the smoothing's sigma must be finite and >= 0 seconds, got " << sigma_seconds;
    throw InvalidArgument(msg.str());
  }
}

Motion smooth_motion(const Motion& m, double sigma_seconds) {
  check_smoothing_sigma(sigma_seconds);
  if (sigma_seconds == 0 || m.frames < 2) return m;
  const double sigma = sigma_seconds / m.frame_time;  // in frames
  if (sigma > static_cast<double>(m.frames)) {
    std::ostringstream msg;
    msg << "the smoothing's sigma (" << sigma_seconds << " s) is longer than the clip ("
        << static_cast<double>(m.frames) * m.frame_time << " s)";
    throw InvalidArgument(msg.str());
  }
  FeaturePipeline pipeline(m.skeleton, 1, FeaturePipeline::choose_body_root(m));
  pipeline.set_reference(m);
  RootOrigin origin;
  const std::vector<double> raw = pipeline.raw_features(m, &origin);
  const auto radius = static_cast<std::int64_t>(std::ceil(3 * sigma));
  std::vector<double> kernel(static_cast<std::size_t>(2 * radius + 1));
  double total = 0;
  for (std::int64_t i = -radius; i <= radius; ++i) {
    const double w =
        std::exp(-0.5 * (static_cast<double>(i) / sigma) * (static_cast<double>(i) / sigma));
    kernel[static_cast<std::size_t>(i + radius)] = w;
    total += w;
  }
  for (double& w : kernel) w /= total;
  const std::int64_t n = m.frames, d = pipeline.raw_dim();
  const auto mirrored = [n](std::int64_t i) {
    while (i < 0 || i >= n) i = i < 0 ? -i : 2 * (n - 1) - i;  // d c b | a b c d | c b a
    return i;
  };
  std::vector<double> smooth(raw.size(), 0.0);
  for (std::int64_t f = 0; f < n; ++f) {
    double* out = smooth.data() + f * d;
    for (std::int64_t i = -radius; i <= radius; ++i) {
      const double w = kernel[static_cast<std::size_t>(i + radius)];
      const double* in = raw.data() + mirrored(f + i) * d;
      for (std::int64_t k = 0; k < d; ++k) out[k] += w * in[k];
    }
  }
  return pipeline.to_motion(smooth, n, origin, m.frame_time);
}

Motion round_trip(const Motion& m, int k, double* relative_error, bool children_in_heading_frame,
                  RootVelocity root_velocity) {
  FeaturePipeline pipeline(m.skeleton, k, FeaturePipeline::choose_body_root(m),
                           children_in_heading_frame, root_velocity);
  pipeline.set_reference(m);
  RootOrigin origin;
  const auto raw = pipeline.raw_features(m, &origin);
  pipeline.fit({raw});
  const Motion reference = downsample(m, k);
  Motion back = pipeline.to_motion(pipeline.denormalize(pipeline.normalize(raw)), reference.frames,
                                   origin, reference.frame_time);
  if (relative_error) {
    const auto a = world_positions(reference), b = world_positions(back);
    const std::size_t nj = m.skeleton.joints.size();
    double lo = 1e300, hi = -1e300, worst = 0;
    for (std::size_t j = 0; j < nj && !a.empty(); ++j) {
      lo = std::min(lo, a[j * 3 + 1]);
      hi = std::max(hi, a[j * 3 + 1]);
    }
    for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::fabs(a[i] - b[i]));
    *relative_error = worst / std::max(hi - lo, 1e-9);
  }
  return back;
}

}  // namespace crbm
