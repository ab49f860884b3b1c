// The motion-quality measures on clips whose answers are known: the built-in gaits (speed =
// stride x cadence), a figure sliding without stepping, a frozen clip.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>

#include "crbm/error.hpp"
#include "crbm/motion/bvh.hpp"
#include "crbm/motion/features.hpp"
#include "crbm/motion/synthetic_gait.hpp"
#include "crbm/motion/viewer.hpp"
#include "crbm/motion_quality.hpp"
#include "shared_data.hpp"

using namespace crbm;

namespace {

// The gait's root speed and cadence (synthetic_gait.cpp): normal, brisk, tired.
struct Known {
  int style;
  double speed, cadence;
};
const Known kKnown[] = {{0, 140 * 0.90, 0.90}, {1, 175 * 1.10, 1.10}, {2, 95 * 0.65, 0.65}};

// The first frame held for `frames` frames, the root moved on by `step` along X each frame: a
// figure that slides without stepping.
Motion sliding(const Motion& m, std::int64_t frames, double step) {
  Motion out = m;
  out.frames = frames;
  const int cc = m.skeleton.channel_count;
  out.values.assign(static_cast<std::size_t>(frames * cc), 0.0);
  for (std::int64_t f = 0; f < frames; ++f) {
    std::copy(m.values.begin(), m.values.begin() + cc, out.values.begin() + f * cc);
    out.values[static_cast<std::size_t>(f * cc)] +=
        step * static_cast<double>(f);  // Xposition of Hips
  }
  return out;
}

// The clip with its root lowered by `total` over its length, linearly (Yposition of Hips): a walk
// whose feet sink.
Motion sinking(const Motion& m, double total) {
  Motion out = m;
  const int cc = m.skeleton.channel_count;
  for (std::int64_t f = 0; f < m.frames; ++f)
    out.values[static_cast<std::size_t>(f * cc + 1)] -=
        total * static_cast<double>(f) / static_cast<double>(m.frames - 1);
  return out;
}

}  // namespace

TEST_CASE("measures of the built-in gaits: body root, up axis, speed, cadence, feet",
          "[core][quality]") {
  for (const Known& k : kKnown) {
    const Motion m = synthetic_gait(k.style, 300, 1);
    INFO(synthetic_gait_styles()[static_cast<std::size_t>(k.style)]);
    const MotionMeasures q = measure_motion(m);
    CHECK(q.finite);
    CHECK(m.skeleton.joints[static_cast<std::size_t>(q.body_root)].name == "Hips");
    CHECK(q.up_axis == 1);
    CHECK(q.up_sign == 1);
    CHECK(q.standing_height > 150);
    CHECK(q.standing_height < 200);
    // Each take's stride and cadence are jittered around the style's (synthetic_gait.cpp).
    CHECK(q.root_speed == Approx(k.speed).epsilon(0.08));
    // The built-in gait's feet clear the ground by only ~3.4 h0 and the heel of some takes dips
    // twice in a stance, so contacts are counted only roughly here (real takes: the data test).
    CHECK(q.stride_frequency > 0.6 * k.cadence);
    CHECK(q.stride_frequency < 1.6 * k.cadence);
    CHECK(q.feet.size() == 4);  // LeftFoot, its End Site, RightFoot, its End Site
    CHECK(q.max_joint_step > 0);
    CHECK(q.mean_joint_step <= q.max_joint_step);
    CHECK(q.jerk > 0);
  }
  // Faster styles measure faster, and the slow style's feet slide less than a sliding figure's.
  CHECK(measure_motion(synthetic_gait(1, 300, 1)).root_speed >
        measure_motion(synthetic_gait(2, 300, 1)).root_speed);
}

TEST_CASE("foot skate: a figure sliding without stepping skates at its speed", "[core][quality]") {
  const Motion walk = synthetic_gait(0, 300, 1);
  const Motion slide = sliding(walk, 120, 2.0);  // 2 cm a frame at 30 fps: 60 cm/s
  const MotionMeasures s = measure_motion(slide);
  CHECK(s.root_speed == Approx(60).epsilon(0.01));
  // One pose throughout: every foot stays at its own lowest level (h = 0, w = 1) and slides at
  // the root's 60 cm/s, so the skate is exactly that.
  CHECK(s.foot_skate == Approx(60).epsilon(0.01));
  CHECK(s.planted_speed == Approx(60).epsilon(0.01));  // every foot-frame is planted
  CHECK(s.planted_fraction == Approx(1));
  CHECK(s.stride_frequency == 0);
  CHECK(s.joint_speed == Approx(0).margin(1e-9));  // the joints do not move relative to the root
  const MotionMeasures w = measure_motion(walk);
  CHECK(w.joint_speed > 10);
  CHECK(w.foot_skate < s.foot_skate);
  // A walk's planted feet are some of its foot-frames. (The built-in gaits swing their legs on a
  // root that advances steadily without pinning the stance foot, so their planted feet move at
  // about the root's speed: that real steps hardly slide is checked on real takes below.)
  CHECK(w.planted_fraction > 0.05);
  CHECK(w.planted_fraction < 0.9);
  MotionQualityOptions stricter;
  stricter.planted_weight = 0.99;
  CHECK(measure_motion(walk, stricter).planted_fraction < w.planted_fraction);
  CHECK(contact_weight(0, 2) == 1);
  CHECK(contact_weight(2, 2) == 0);
  CHECK(contact_weight(0.585 * 2, 2) == Approx(0.5).margin(1e-3));
  CHECK(contact_weight(0, 0) == 0);
}

TEST_CASE("ground level drift: a walk keeps its level, a walk whose feet sink does not",
          "[core][quality]") {
  // One pose pushed along keeps its level exactly. Lowered by 2 h0 over its 120 frames (four
  // windows of a second, one to a quarter), each window's lowest point is its last frame's:
  // frames 29 and 119, 90/119 of the way apart.
  const Motion pose = sliding(synthetic_gait(0, 300, 1), 120, 2.0);
  const MotionMeasures still = measure_motion(pose);
  CHECK(still.level_drift == Approx(0).margin(1e-9));
  const double h0 = still.contact_height;
  CHECK(measure_motion(sinking(pose, 2 * h0)).level_drift == Approx(-2.0 * 90 / 119).epsilon(1e-6));
  // Rising is positive, and a clip under 4 s is measured over quarters of its frames: 60 frames,
  // windows of 15, lowest points at frames 0 and 45 when rising.
  CHECK(measure_motion(sinking(pose, -2 * h0)).level_drift == Approx(2.0 * 90 / 119).epsilon(1e-6));
  Motion short_pose = pose;
  short_pose.frames = 60;
  short_pose.values.resize(static_cast<std::size_t>(60 * pose.skeleton.channel_count));
  CHECK(measure_motion(sinking(short_pose, -2 * h0)).level_drift ==
        Approx(2.0 * 45 / 59).epsilon(1e-6));
  for (const Known& k : kKnown) {
    INFO(synthetic_gait_styles()[static_cast<std::size_t>(k.style)]);
    // The built-in gaits bob on a steady root and their step does not last a whole second, so
    // a second's lowest point varies with the gait's phase: within 0.25 h0 over 10 s (real
    // takes: the data test below). Sinking by 2 h0 moves the last quarter's seconds (8-10 s)
    // about 0.8 of that further down than the first quarter's (0-2 s).
    const Motion walk = synthetic_gait(k.style, 300, 1);
    const MotionMeasures level = measure_motion(walk);
    CHECK(std::fabs(level.level_drift) < 0.25);
    CHECK(measure_motion(sinking(walk, 2 * level.contact_height)).level_drift ==
          Approx(level.level_drift - 1.6).margin(0.15));
  }
}

TEST_CASE("freezing: a clip that stops is frozen for as long as it stands still",
          "[core][quality]") {
  const Motion walk = synthetic_gait(0, 300, 1);
  const MotionMeasures reference = measure_motion(walk);
  CHECK(longest_freeze(reference, reference) == 0);
  const Motion still = sliding(walk, 90, 0.0);  // 3 s of one pose
  const MotionMeasures q = measure_motion(still);
  CHECK(longest_freeze(q, reference) == Approx(89.0 / 30).epsilon(0.02));
}

TEST_CASE("evaluate_motion: real takes against themselves, a blend, a transition, and bad labels",
          "[core][quality]") {
  const auto& names = synthetic_gait_styles();
  std::vector<LabelledClip> reference, generated;
  for (int s = 0; s < 3; ++s) {
    for (std::uint64_t seed = 1; seed <= 2; ++seed) {
      reference.push_back({names[static_cast<std::size_t>(s)] + std::to_string(seed),
                           names[static_cast<std::size_t>(s)], synthetic_gait(s, 240, seed)});
    }
  }
  // The reference itself as the generated clips: every per-style mean is the reference's.
  for (const auto& c : reference) generated.push_back({"copy of " + c.name, c.style, c.motion});
  // "normal + brisk" as a normal walk (another take): its speed and pose sit near the normal end.
  generated.push_back({"blend", "normal+brisk", synthetic_gait(0, 240, 9)});
  generated.push_back({"transition", "normal>tired", synthetic_gait(0, 240, 9)});
  const QualityReport r = evaluate_motion(generated, reference);
  CHECK(r.reference_recognised == r.reference_clips);
  REQUIRE(r.styles.size() == 3);
  CHECK(r.clips == 6);
  CHECK(r.recognised == 6);
  for (const auto& q : r.styles) {
    INFO(q.style);
    CHECK(q.clips == 2);
    CHECK(std::fabs(q.speed_error) < 1e-12);
    CHECK(q.skate_ratio == Approx(1).epsilon(1e-12));
    CHECK(q.longest_freeze == 0);
  }
  CHECK(r.mean_abs_speed_error < 1e-12);
  REQUIRE(r.blends.size() == 1);
  CHECK(std::fabs(r.blends[0].speed_position) < 0.1);
  CHECK(std::fabs(r.blends[0].pose_position) < 0.25);
  // The generated styles are the reference's copies, so the own-style positions are the same.
  CHECK(r.blends[0].own_styles);
  CHECK(r.blends[0].own_speed_position == Approx(r.blends[0].speed_position).margin(1e-9));
  CHECK(r.blends[0].own_pose_position == Approx(r.blends[0].pose_position).margin(1e-9));
  {
    // Against generated styles of their own: the blend is the generated normal clip itself, so
    // it sits at the generated normal's end (0), while the reference's positions stay.
    const Motion own_normal = synthetic_gait(0, 240, 9), own_brisk = synthetic_gait(1, 240, 5);
    const QualityReport own = evaluate_motion({{"normal", "normal", own_normal},
                                               {"brisk", "brisk", own_brisk},
                                               {"blend", "normal+brisk", own_normal}},
                                              reference);
    REQUIRE(own.blends.size() == 1);
    CHECK(own.blends[0].own_styles);
    CHECK(own.blends[0].own_speed_position == Approx(0).margin(1e-12));
    CHECK(own.blends[0].own_pose_position == Approx(0).margin(1e-12));
    CHECK(own.blends[0].speed_position == Approx(r.blends[0].speed_position).margin(1e-12));
    // Without generated clips of both styles there is no own-style position.
    const QualityReport alone = evaluate_motion(
        {{"normal", "normal", own_normal}, {"blend", "normal+brisk", own_normal}}, reference);
    REQUIRE(alone.blends.size() == 1);
    CHECK_FALSE(alone.blends[0].own_styles);
  }
  REQUIRE(r.transitions.size() == 1);
  CHECK(r.transitions[0].jump <= 1.0);
  // The per-style targets: the copies meet them all; a style 20% too fast, or skating 1.5x, or
  // not recognised, misses them.
  CHECK(targets_met(r).met == std::vector<std::string>{"normal", "brisk", "tired"});
  QualityReport off = r;
  off.styles[0].speed_error = 0.2;
  off.styles[1].skate_ratio = 1.5;
  off.styles[2].recognised = 1;
  CHECK(targets_met(off).missed == std::vector<std::string>{"normal", "brisk", "tired"});
  CHECK(targets_met(off, {0.25, 1.6}).missed == std::vector<std::string>{"tired"});
  // The stride rate counts only when asked for: a style whose feet step half as often misses
  // then, and only then.
  QualityReport glide = r;
  glide.styles[1].stride_error = -0.5;
  CHECK(targets_met(glide).missed.empty());
  CHECK(targets_met(glide, {0.10, 1.3, 0.25}).missed == std::vector<std::string>{"brisk"});
  CHECK(targets_met(glide, {0.10, 1.3, 0.6}).missed.empty());
  // So does the ground level: a style whose furthest clip sinks by 1 h0 misses it only when
  // asked for, and a bound above the drift meets it. (The copies drift as their takes do.)
  for (const StyleQuality& q : r.styles) {
    CHECK(std::fabs(q.level_drift) < 0.25);
    CHECK(q.level_drift == q.reference_level_drift);
  }
  QualityReport sink = r;
  sink.styles[2].level_drift = -1.0;
  CHECK(targets_met(sink).missed.empty());
  CHECK(targets_met(sink, {0.10, 1.3, 0, 0.5}).missed == std::vector<std::string>{"tired"});
  CHECK(targets_met(sink, {0.10, 1.3, 0, 1.2}).missed.empty());
  // Measured: a style's drift is its furthest clip's, either way, and the report carries it.
  {
    const Motion& walk = reference[0].motion;
    const double h0 = measure_motion(walk).contact_height;
    const Motion sunk = sinking(walk, 2 * h0), risen = sinking(walk, -h0);
    const QualityReport d =
        evaluate_motion({{"sunk", "normal", sunk}, {"risen", "normal", risen}}, reference);
    REQUIRE(d.styles.size() == 1);
    CHECK(d.styles[0].level_drift == measure_motion(sunk).level_drift);
    CHECK(d.styles[0].level_drift < -1.0);
    CHECK(targets_met(d, {0.5, 5, 0, 0.5}).missed == std::vector<std::string>{"normal"});
    CHECK(targets_met(d, {0.5, 5, 0, 0}).missed.empty());
  }
  // The copies step as their takes do; one pose pushed along the ground does not step at all.
  for (const StyleQuality& q : r.styles) CHECK(q.stride_error == Approx(0).margin(1e-9));
  const QualityReport pushed =
      evaluate_motion({{"pushed", "normal", sliding(reference[0].motion, 240, 3.0)}}, reference);
  REQUIRE(pushed.styles.size() == 1);
  CHECK(pushed.styles[0].stride_frequency == 0);
  CHECK(pushed.styles[0].stride_error == Approx(-1));
  for (const MotionTargets& bad :
       {MotionTargets{0, 1.3, 0}, MotionTargets{0.1, -1, 0}, MotionTargets{0.1, 1.3, -0.1},
        MotionTargets{0.1, 1.3, std::nan("")}, MotionTargets{0.1, 1.3, 0, -0.5},
        MotionTargets{0.1, 1.3, 0, std::nan("")}})
    CHECK_THROWS_AS(targets_met(r, bad), InvalidArgument);
  // Every target at once: the styles, a blend between its styles' takes, a transition without a
  // jump or a freeze (a walk: it does not freeze). Each of them alone can miss it.
  CHECK(r.transitions[0].longest_freeze == 0);
  QualityReport all = r;
  all.blends[0].between = true;
  CHECK(targets_met(all).all_met());
  CHECK(targets_met(all).blends_missed.empty());
  CHECK(targets_met(all).transitions_missed.empty());
  off.blends[0].between = true;
  CHECK_FALSE(targets_met(off).all_met());  // the styles miss
  QualityReport apart = all, jump = all, frozen = all, broken = all;
  apart.blends[0].between = false;
  jump.transitions[0].jump = 1.2;
  frozen.transitions[0].longest_freeze = 0.1;
  broken.transitions[0].jump = std::nan("");
  CHECK(targets_met(apart).blends_missed == std::vector<std::string>{"blend"});
  for (const QualityReport* t : {&jump, &frozen, &broken})
    CHECK(targets_met(*t).transitions_missed == std::vector<std::string>{"transition"});
  for (const QualityReport* t : {&apart, &jump, &frozen, &broken}) {
    CHECK(targets_met(*t).missed.empty());
    CHECK_FALSE(targets_met(*t).all_met());
  }
  // A style the reference does not have, and a reference of one style.
  generated.push_back({"odd", "hopping", synthetic_gait(0, 60, 1)});
  CHECK_THROWS_WITH(
      evaluate_motion(generated, reference),
      Catch::Contains("'hopping' is not one of the reference's: normal, brisk, tired"));
  CHECK_THROWS_WITH(evaluate_motion({}, {reference[0]}), Catch::Contains("at least two styles"));
  CHECK_THROWS_WITH(foot_joints(reference[0].motion.skeleton, {"Tail"}),
                    Catch::Contains("'Tail' is not a joint"));
}

TEST_CASE(
    "on real takes (bandai2): the body below a motionless root, Y up, plausible strides and speeds",
    "[core][quality][data]") {
  const std::string dir = shared_data_dir() + "/bandai2-walk";
  if (!std::filesystem::is_directory(dir)) {
    WARN("CRBM_SKIP: " << dir << " not found");
    return;
  }
  double speed[3] = {0, 0, 0};
  const char* styles[3] = {"elderly", "normal", "active"};
  for (int s = 0; s < 3; ++s) {
    for (const char* take : {"001", "005"}) {
      const Motion m = read_bvh(dir + "/dataset-2_walk_" + styles[s] + "_" + take + ".bvh");
      INFO(styles[s] << " " << take);
      const MotionMeasures q = measure_motion(m);
      // joint_Root stays at the origin; Hips carries the walk.
      CHECK(m.skeleton.joints[static_cast<std::size_t>(q.body_root)].name == "Hips");
      CHECK_FALSE(q.body[0]);
      CHECK(q.up_axis == 1);
      CHECK(q.up_sign == 1);
      CHECK(q.stride_frequency > 0.7);
      CHECK(q.stride_frequency < 1.5);
      // (Foot skate is not small for every real style: an elderly shuffle keeps its swinging
      // feet within h0 of the ground, 19 cm/s at 76 cm/s in take 005.)
      CHECK(q.foot_skate < 0.3 * q.root_speed);
      // A real step hardly slides: planted feet at 4-10% of the walk's speed in these takes.
      CHECK(q.planted_fraction > 0.1);
      CHECK(q.planted_speed < 0.15 * q.root_speed);
      // Real steps land on one floor: the ground level moves 0.06 h0 at most in these takes.
      CHECK(std::fabs(q.level_drift) < 0.15);
      speed[s] += q.root_speed / 2;
      // The viewer follows the same body root.
      const std::string page = viewer_html({{"take", m, {}, {}}}, "t");
      CHECK(page.find("\"body\": " + std::to_string(q.body_root)) != std::string::npos);
      CHECK(page.find("\"inbody\": [0,1,") !=
            std::string::npos);  // joint_Root is no part of the figure
    }
  }
  CHECK(speed[0] < speed[1]);
  CHECK(speed[1] < speed[2]);
}

TEST_CASE("one body root for every clip of an evaluation, as most reference takes choose",
          "[core][quality]") {
  const Motion walk = synthetic_gait(0, 120, 1);
  MotionQualityOptions o;
  CHECK(measure_motion(walk, o).body_root == 0);  // Hips, whose translation moves
  o.body_root = 1;
  CHECK(measure_motion(walk, o).body_root == 1);
  o.body_root = static_cast<int>(walk.skeleton.joints.size());
  CHECK_THROWS_WITH(measure_motion(walk, o), Catch::Contains("the body root's joint index is"));
  CHECK(reference_body_root({}) == -1);
  CHECK(reference_body_root({{"a", "normal", walk}, {"b", "brisk", synthetic_gait(1, 120, 1)}}) ==
        0);
}

TEST_CASE("evaluate_motion on bandai1: a take too short to move its hips is measured as the others",
          "[core][quality][data]") {
  // dataset-1_walk_normal_002 holds 31 frames in which the hips' translation does not move but
  // the motionless scene root's does a little: alone it would be measured about joint_Root, and
  // its style windows would not match the other takes'.
  const std::string dir = shared_data_dir() + "/bandai1-walk";
  if (!std::filesystem::exists(dir + "/dataset-1_walk_normal_002.bvh")) {
    WARN("CRBM_SKIP: " << dir << " not found");
    return;
  }
  std::vector<LabelledClip> reference, generated;
  for (const std::string style : {"active", "normal", "sad"}) {
    reference.push_back(
        {style + " 002", style, read_bvh(dir + "/dataset-1_walk_" + style + "_002.bvh")});
    generated.push_back(
        {style + " 001", style, read_bvh(dir + "/dataset-1_walk_" + style + "_001.bvh")});
  }
  const Motion& short_take = reference[1].motion;
  REQUIRE(short_take.frames < 40);
  const int hips = short_take.skeleton.find("Hips");
  CHECK(FeaturePipeline::choose_body_root(short_take) != hips);
  CHECK(reference_body_root(reference) == hips);
  const QualityReport r = evaluate_motion(generated, reference);
  CHECK(r.reference_clips == 3);
  CHECK(r.clips == 3);
  CHECK(r.body_root == hips);  // the report says which, and the page draws with it
  MotionQualityOptions fixed;
  fixed.body_root = 0;
  CHECK(evaluate_motion(generated, reference, fixed).body_root == 0);
}
