#include "crbm/motion/synthetic_gait.hpp"

#include <cmath>
#include <random>

#include "crbm/error.hpp"

namespace crbm {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct GaitStyle {
  double stride;   // cm per gait cycle (two steps)
  double cadence;  // gait cycles per second
  double arm;      // arm swing amplitude, degrees
  double lean;     // forward lean of the spine, degrees
  double bounce;   // vertical hip motion, cm
  double knee;     // peak knee flexion, degrees
};

const GaitStyle kStyles[] = {
    {140, 0.90, 20, 3, 2.0, 45},  // normal
    {175, 1.10, 38, 6, 3.0, 55},  // brisk
    {95, 0.65, 7, 16, 1.0, 30},   // tired
    {135, 1.00, 25, 0, 7.0, 60},  // bouncy
    {115, 0.85, 4, 1, 0.8, 14},   // stiff
};

const char* const kRot = "Zrotation Xrotation Yrotation";

Skeleton gait_skeleton() {
  const std::string bvh =
      std::string(
          "HIERARCHY\nROOT Hips\n{\n OFFSET 0 95 0\n CHANNELS 6 Xposition Yposition Zposition ") +
      kRot + "\n JOINT Spine\n {\n  OFFSET 0 12 0\n  CHANNELS 3 " + kRot +
      "\n  JOINT Chest\n  {\n   OFFSET 0 15 0\n   CHANNELS 3 " + kRot +
      "\n   JOINT Neck\n   {\n    OFFSET 0 20 0\n    CHANNELS 3 " + kRot +
      "\n    JOINT Head\n    {\n     OFFSET 0 10 0\n     CHANNELS 3 " + kRot +
      "\n     End Site\n     {\n      OFFSET 0 16 0\n     }\n    }\n   }\n"
      "   JOINT LeftUpperArm\n   {\n    OFFSET 17 17 0\n    CHANNELS 3 " +
      kRot + "\n    JOINT LeftLowerArm\n    {\n     OFFSET 0 -28 0\n     CHANNELS 3 " + kRot +
      "\n     End Site\n     {\n      OFFSET 0 -26 0\n     }\n    }\n   }\n"
      "   JOINT RightUpperArm\n   {\n    OFFSET -17 17 0\n    CHANNELS 3 " +
      kRot + "\n    JOINT RightLowerArm\n    {\n     OFFSET 0 -28 0\n     CHANNELS 3 " + kRot +
      "\n     End Site\n     {\n      OFFSET 0 -26 0\n     }\n    }\n   }\n  }\n }\n"
      " JOINT LeftUpperLeg\n {\n  OFFSET 9 -4 0\n  CHANNELS 3 " +
      kRot + "\n  JOINT LeftLowerLeg\n  {\n   OFFSET 0 -43 0\n   CHANNELS 3 " + kRot +
      "\n   JOINT LeftFoot\n   {\n    OFFSET 0 -43 0\n    CHANNELS 3 " + kRot +
      "\n    End Site\n    {\n     OFFSET 0 -5 15\n    }\n   }\n  }\n }\n"
      " JOINT RightUpperLeg\n {\n  OFFSET -9 -4 0\n  CHANNELS 3 " +
      kRot + "\n  JOINT RightLowerLeg\n  {\n   OFFSET 0 -43 0\n   CHANNELS 3 " + kRot +
      "\n   JOINT RightFoot\n   {\n    OFFSET 0 -43 0\n    CHANNELS 3 " + kRot +
      "\n    End Site\n    {\n     OFFSET 0 -5 15\n    }\n   }\n  }\n }\n}\n"
      "MOTION\nFrames: 0\nFrame Time: 0.0333333333333\n";
  return parse_bvh(bvh, "synthetic gait skeleton").skeleton;
}

}  // namespace

const std::vector<std::string>& synthetic_gait_styles() {
  static const std::vector<std::string> names = {"normal", "brisk", "tired", "bouncy", "stiff"};
  return names;
}

Motion synthetic_gait(int style, std::int64_t frames, std::uint64_t seed) {
  if (style < 0 || style >= static_cast<int>(synthetic_gait_styles().size())) {
    throw InvalidArgument("synthetic gait: style index " + std::to_string(style) + " out of range");
  }
  if (frames < 1) throw InvalidArgument("synthetic gait: frames must be >= 1");
  std::mt19937_64 gen(seed * 1000003ULL + static_cast<std::uint64_t>(style));
  std::uniform_real_distribution<double> vary(0.94, 1.06), unit(0.0, 1.0);
  std::normal_distribution<double> jitter(0.0, 0.05);  // a trace of sensor noise (degrees)
  GaitStyle g = kStyles[style];
  g.stride *= vary(gen);
  g.cadence *= vary(gen);
  g.arm *= vary(gen);
  g.lean *= vary(gen);
  g.bounce *= vary(gen);
  g.knee *= vary(gen);
  const double turn = (unit(gen) - 0.5) * 10.0;  // degrees per second
  double heading = unit(gen) * 360.0;
  double phase = unit(gen) * 2 * kPi;
  double x = (unit(gen) - 0.5) * 200, z = (unit(gen) - 0.5) * 200;
  Motion m;
  m.skeleton = gait_skeleton();
  m.frame_time = 1.0 / 30;
  m.frames = frames;
  const int c = m.skeleton.channel_count;
  m.values.assign(static_cast<std::size_t>(frames * c), 0.0);
  const auto set = [&](std::int64_t f, const char* joint, double zr, double xr, double yr) {
    const int j = m.skeleton.find(joint);
    const int first = m.skeleton.joints[static_cast<std::size_t>(j)].first_channel;
    const int base =
        m.skeleton.joints[static_cast<std::size_t>(j)].channels.size() == 6 ? first + 3 : first;
    double* v = m.values.data() + f * c + base;
    v[0] = zr == 0 ? 0.0 : zr + jitter(gen);
    v[1] = xr == 0 ? 0.0 : xr + jitter(gen);
    v[2] = yr == 0 ? 0.0 : yr + jitter(gen);
  };
  const double dt = m.frame_time;
  for (std::int64_t f = 0; f < frames; ++f) {
    const double s = std::sin(phase), co = std::cos(phase);
    double* root = m.values.data() + f * c;
    root[0] = x;
    root[1] = 95 - 2.5 + g.bounce * std::cos(2 * phase);
    root[2] = z;
    set(f, "Hips", 3.0 * s, g.lean * 0.3, heading + 4.0 * s);
    set(f, "Spine", -1.5 * s, g.lean * 0.4, -3.0 * s);
    set(f, "Chest", 0, g.lean * 0.3, -2.0 * s);
    set(f, "Neck", 0, -g.lean * 0.5, 0);
    set(f, "Head", 0, -g.lean * 0.3 + 2.0 * std::cos(2 * phase), 0);
    const double hip = 0.5 * g.stride / 95.0 * 180 / kPi * 0.5;  // hip swing from stride
    set(f, "LeftUpperLeg", 0, -hip * s, 0);
    set(f, "RightUpperLeg", 0, hip * s, 0);
    set(f, "LeftLowerLeg", 0, g.knee * 0.5 * (1 - std::cos(phase + 0.9)), 0);
    set(f, "RightLowerLeg", 0, g.knee * 0.5 * (1 - std::cos(phase + kPi + 0.9)), 0);
    set(f, "LeftFoot", 0, -8.0 * co, 0);
    set(f, "RightFoot", 0, 8.0 * co, 0);
    set(f, "LeftUpperArm", -6, g.arm * s, 0);
    set(f, "RightUpperArm", 6, -g.arm * s, 0);
    set(f, "LeftLowerArm", 0, -10 - 0.4 * g.arm * (1 + s), 0);
    set(f, "RightLowerArm", 0, -10 - 0.4 * g.arm * (1 - s), 0);
    // Advance: speed = stride * cadence along the heading.
    const double speed = g.stride * g.cadence;
    const double h = heading * kPi / 180;
    x += std::sin(h) * speed * dt;
    z += std::cos(h) * speed * dt;
    heading += turn * dt;
    phase += 2 * kPi * g.cadence * dt;
  }
  return m;
}

MotionDataset synthetic_gait_dataset(int per_style, std::int64_t frames, std::uint64_t seed) {
  if (per_style < 1) throw InvalidArgument("synthetic gait: need at least one take per style");
  std::vector<Take> takes;
  const auto& styles = synthetic_gait_styles();
  for (int s = 0; s < static_cast<int>(styles.size()); ++s) {
    for (int k = 0; k < per_style; ++k) {
      Take t;
      t.name =
          "synthetic_" + styles[static_cast<std::size_t>(s)] + "_" + std::to_string(k + 1) + ".bvh";
      t.path = "(built in) " + t.name;
      t.style = s;
      t.motion = synthetic_gait(s, frames, seed + static_cast<std::uint64_t>(k) * 7919);
      takes.push_back(std::move(t));
    }
  }
  return make_motion_dataset(std::move(takes), styles, 1);
}

}  // namespace crbm
