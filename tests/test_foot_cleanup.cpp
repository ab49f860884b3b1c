// The foot clean-up: on the built-in gait with skate put in (the root wobbling under planted
// feet), on the clean gait, on a real take, and its refusals.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <limits>

#include "crbm/error.hpp"
#include "crbm/motion/foot_cleanup.hpp"
#include "crbm/motion/kinematics.hpp"
#include "crbm/motion/synthetic_gait.hpp"
#include "crbm/motion_quality.hpp"
#include "shared_data.hpp"

using namespace crbm;

namespace {

// Marching in place on the built-in skeleton: legs bent a little, each foot lifted in turn for
// a quarter of a 2.4 s cycle (hip flexed, knee bent, foot kept level), the other planted. With
// `sway` the root also sways sideways and back by that many cm: the planted feet slide with it.
Motion marching(std::int64_t frames, double sway) {
  Motion m = synthetic_gait(0, frames, 1);
  const Skeleton& sk = m.skeleton;
  const int cc = sk.channel_count;
  std::fill(m.values.begin(), m.values.end(), 0.0);
  const auto rot_x = [&](const char* joint) {  // channels are Z X Y
    return sk.joints[static_cast<std::size_t>(sk.find(joint))].first_channel + 1;
  };
  const double kPi = 3.14159265358979323846;
  for (std::int64_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) * m.frame_time;
    double* v = m.values.data() + f * cc;
    v[0] = sway * std::sin(2 * kPi * 0.7 * t);
    v[1] = 90;
    v[2] = 0.7 * sway * std::sin(2 * kPi * 1.1 * t + 1);
    for (int side = 0; side < 2; ++side) {
      // The lift: a bump over the side's third of the cycle.
      const double phase = std::fmod(t / 2.4 + 0.5 * side, 1.0);
      const double lift = phase < 0.25 ? std::pow(std::sin(4 * kPi * phase), 2) : 0.0;
      const double hip = 15 + 35 * lift, knee = -30 - 50 * lift;
      v[rot_x(side == 0 ? "LeftUpperLeg" : "RightUpperLeg")] = -hip;  // flexion: the knee forward
      v[rot_x(side == 0 ? "LeftLowerLeg" : "RightLowerLeg")] = -knee;
      v[rot_x(side == 0 ? "LeftFoot" : "RightFoot")] = -(hip + knee);  // the foot level
    }
  }
  return m;
}

// The channels the clean-up may change: the rotations of every leg's hip, knee, ankle and toe.
std::vector<bool> leg_rotations(const Skeleton& sk, const std::vector<CleanedLeg>& legs) {
  std::vector<bool> mine(static_cast<std::size_t>(sk.channel_count), false);
  for (const auto& leg : legs) {
    for (int j : {leg.hip, leg.knee, leg.ankle, leg.toe}) {
      const Joint& joint = sk.joints[static_cast<std::size_t>(j)];
      for (std::size_t c = 0; c < joint.channels.size(); ++c) {
        if (is_rotation(joint.channels[c]))
          mine[static_cast<std::size_t>(joint.first_channel) + c] = true;
      }
    }
  }
  return mine;
}

Vec3 position(const std::vector<double>& world, const Motion& m, std::int64_t f, int joint) {
  const std::size_t b =
      (static_cast<std::size_t>(f) * m.skeleton.joints.size() + static_cast<std::size_t>(joint)) *
      3;
  return {world[b], world[b + 1], world[b + 2]};
}

}  // namespace

TEST_CASE("clean-up legs: the built-in skeleton's two legs, and the refusals", "[core][cleanup]") {
  const Skeleton sk = synthetic_gait(0, 10, 1).skeleton;
  const auto legs = cleanup_legs(sk);
  REQUIRE(legs.size() == 2);
  CHECK(sk.joints[static_cast<std::size_t>(legs[0].hip)].name == "LeftUpperLeg");
  CHECK(sk.joints[static_cast<std::size_t>(legs[0].knee)].name == "LeftLowerLeg");
  CHECK(sk.joints[static_cast<std::size_t>(legs[0].ankle)].name == "LeftFoot");
  CHECK(sk.joints[static_cast<std::size_t>(legs[0].toe)].end_site);
  CHECK(legs[0].tip == -1);  // an End Site cannot turn
  CHECK(sk.joints[static_cast<std::size_t>(legs[1].ankle)].name == "RightFoot");
  CHECK(cleanup_legs(sk, {"RightFoot"}).size() == 1);
  CHECK_THROWS_WITH(cleanup_legs(sk, {"Tail"}), Catch::Contains("'Tail' is not a joint"));
  CHECK_THROWS_WITH(cleanup_legs(sk, {"Spine"}),
                    Catch::Contains("needs a knee"));  // Hips has no parent
  const Motion small = parse_bvh(
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 90 0\n CHANNELS 6 Xposition Yposition Zposition "
      "Zrotation Xrotation Yrotation\n"
      " JOINT Thigh\n {\n  OFFSET 0 -40 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n"
      "  JOINT Shin\n  {\n   OFFSET 0 -40 0\n   CHANNELS 1 Xrotation\n"
      "   JOINT Foot\n   {\n    OFFSET 0 -40 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
      "    End Site\n    {\n     OFFSET 0 0 10\n    }\n   }\n  }\n }\n}\nMOTION\nFrames: 0\nFrame "
      "Time: 0.0333\n",
      "one leg");
  CHECK_THROWS_WITH(cleanup_legs(small.skeleton),
                    Catch::Contains("'Shin', which has 1 rotation channels: it needs 3"));
  const Motion no_legs = parse_bvh(
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n"
      " End Site\n {\n  OFFSET 0 10 0\n }\n}\nMOTION\nFrames: 0\nFrame Time: 0.0333\n",
      "no legs");
  CHECK_THROWS_WITH(cleanup_legs(no_legs.skeleton),
                    Catch::Contains("no joint is named like an ankle"));
}

TEST_CASE(
    "clean-up: planted feet under a wobbling root stay where they were put, and nothing else "
    "changes",
    "[core][cleanup]") {
  const Motion still = marching(300, 0.0), wobbly = marching(300, 2.0);
  FootCleanupReport report;
  const Motion clean = clean_feet(wobbly, {}, &report);
  REQUIRE(report.legs.size() == 2);
  REQUIRE(clean.frames == wobbly.frames);
  // Only the legs' rotation channels changed, and the root is the wobbling one still.
  const auto mine = leg_rotations(wobbly.skeleton, report.legs);
  const int cc = wobbly.skeleton.channel_count;
  int changed = 0;
  for (std::int64_t f = 0; f < wobbly.frames; ++f) {
    for (int c = 0; c < cc; ++c) {
      const auto i = static_cast<std::size_t>(f * cc + c);
      if (!mine[static_cast<std::size_t>(c)]) {
        REQUIRE(clean.values[i] == wobbly.values[i]);
      } else if (clean.values[i] != wobbly.values[i]) {
        ++changed;
      }
    }
  }
  CHECK(changed > 0);
  CHECK(report.frames_changed > 0);
  // Each leg plants once per 2.4 s cycle (10 s).
  const std::vector<double> world = world_positions(clean);
  for (const auto& leg : report.legs) {
    int ankle_contacts = 0;
    for (const auto& c : leg.contacts) {
      if (c.joint != leg.ankle) continue;
      ++ankle_contacts;
      // While the ankle is planted, it is held at its pin (the IK reaches it here).
      for (std::int64_t f = c.begin; f < c.end; ++f) {
        const Vec3 p = position(world, clean, f, leg.ankle);
        for (int k = 0; k < 3; ++k)
          REQUIRE(p[static_cast<std::size_t>(k)] ==
                  Approx(c.pin[static_cast<std::size_t>(k)]).margin(1e-6));
      }
    }
    CHECK(ankle_contacts >= 4);
    CHECK(ankle_contacts <= 5);
    CHECK(leg.unreachable_frames == 0);
  }
  // The feet skate much less, and the measures of the figure as a whole do not change.
  const MotionMeasures before = measure_motion(wobbly), after = measure_motion(clean),
                       planted = measure_motion(still);
  INFO("skate: planted " << planted.foot_skate << ", swaying " << before.foot_skate << ", cleaned "
                         << after.foot_skate);
  // Marching, a foot near the floor moves as it lifts and lands (the measure counts that too);
  // the sway triples the skate; cleaned, the feet skate less than even the clip without sway.
  CHECK(before.foot_skate > 2 * planted.foot_skate);
  CHECK(after.foot_skate < planted.foot_skate);
  CHECK(after.root_speed == before.root_speed);
  CHECK(after.standing_height == Approx(before.standing_height).epsilon(0.01));
  // Bones keep their lengths (the clean-up turns joints only): the hip-ankle distance stays within
  // the two bones' reach.
  for (const auto& leg : report.legs) {
    for (std::int64_t f = 0; f < clean.frames; f += 7) {
      const Vec3 h = position(world, clean, f, leg.hip), k = position(world, clean, f, leg.knee);
      const Vec3 h0 = position(world_positions(wobbly), wobbly, f, leg.hip),
                 k0 = position(world_positions(wobbly), wobbly, f, leg.knee);
      const auto dist = [](const Vec3& a, const Vec3& b) {
        return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
      };
      REQUIRE(dist(h, k) == Approx(dist(h0, k0)).epsilon(1e-9));
      REQUIRE(dist(h, h0) == Approx(0).margin(1e-9));  // the hips do not move
    }
  }
}

TEST_CASE("clean-up: feet already planted are left as they are", "[core][cleanup]") {
  // The contacts hold a foot from where it slows down near the floor until it rises or speeds
  // off, so only the frames of lifting and landing move (here the knee carries the foot forward
  // by a few cm before it is 2.5 cm up): wherever both feet stay put for the blend either side,
  // the clip is unchanged.
  const Motion still = marching(240, 0.0);
  FootCleanupReport report;
  const Motion clean = clean_feet(still, {}, &report);
  const std::vector<double> world = world_positions(still);
  const int margin = static_cast<int>(std::lround(FootCleanupOptions{}.blend * 30)) + 2,
            cc = still.skeleton.channel_count;
  int compared = 0;
  for (std::int64_t f = margin; f + margin < still.frames; ++f) {
    bool planted = true;
    for (const auto& leg : report.legs) {
      for (std::int64_t g = f - margin; g <= f + margin; ++g) {
        const Vec3 a = position(world, still, g, leg.ankle),
                   b = position(world, still, f, leg.ankle);
        planted = planted && a == b;
      }
    }
    if (!planted) continue;
    ++compared;
    for (int c = 0; c < cc; ++c) {
      const auto i = static_cast<std::size_t>(f * cc + c);
      REQUIRE(clean.values[i] == Approx(still.values[i]).margin(1e-6));
    }
  }
  CHECK(compared > 20);
  for (const auto& leg : report.legs) {
    CHECK(leg.contacts.size() >= 6);
    INFO("mean ankle move " << leg.mean_correction << ", largest " << leg.largest_correction);
    CHECK(leg.mean_correction < 2.0);
    CHECK(leg.largest_correction < 5.0);
  }
}

TEST_CASE("clean-up: refusals", "[core][cleanup]") {
  const Motion walk = synthetic_gait(0, 60, 1);
  Motion short_clip = walk;
  short_clip.frames = 3;
  short_clip.values.resize(static_cast<std::size_t>(3 * walk.skeleton.channel_count));
  CHECK_THROWS_AS(clean_feet(short_clip), InvalidArgument);
  Motion broken = walk;
  broken.values[100] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(clean_feet(broken), Catch::Contains("not finite"));
  Motion timeless = walk;
  timeless.frame_time = 0;
  CHECK_THROWS_WITH(clean_feet(timeless), Catch::Contains("positive frame time"));
  FootCleanupOptions bad;
  bad.height_fraction = 0;
  CHECK_THROWS_WITH(clean_feet(walk, bad), Catch::Contains("must be > 0"));
  bad = {};
  bad.ankles = {"Nose"};
  CHECK_THROWS_WITH(clean_feet(walk, bad), Catch::Contains("'Nose' is not a joint"));
}

TEST_CASE("clean-up on a real take: the feet move by about a centimetre and skate no more",
          "[core][cleanup][data]") {
  const std::string path = shared_data_dir() + "/bandai2-walk/dataset-2_walk_normal_001.bvh";
  if (!std::filesystem::exists(path)) {
    WARN("CRBM_SKIP: " << path << " not found");
    return;
  }
  const Motion take = read_bvh(path);
  FootCleanupReport report;
  const Motion clean = clean_feet(take, {}, &report);
  const MotionMeasures before = measure_motion(take), after = measure_motion(clean);
  INFO("skate " << before.foot_skate << " -> " << after.foot_skate);
  CHECK(after.foot_skate <= before.foot_skate);
  CHECK(after.root_speed == before.root_speed);
  CHECK(after.stride_frequency == Approx(before.stride_frequency).epsilon(0.25));
  REQUIRE(report.legs.size() == 2);
  for (const auto& leg : report.legs) {
    INFO("mean ankle move " << leg.mean_correction << " cm, largest " << leg.largest_correction);
    CHECK(leg.contacts.size() >= 8);
    CHECK(leg.mean_correction < 2.0);
  }
}
