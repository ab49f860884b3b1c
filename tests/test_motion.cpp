// Motion data: the BVH parser and writer, rotations, forward kinematics, the feature pipeline's
// round trip on every BVH set in ../shared/data and on the synthetic gaits, datasets and labels.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>

#include "crbm/error.hpp"
#include "crbm/io.hpp"
#include "crbm/motion/bvh.hpp"
#include "crbm/motion/dataset.hpp"
#include "crbm/motion/features.hpp"
#include "crbm/motion/foot_cleanup.hpp"
#include "crbm/motion/kinematics.hpp"
#include "crbm/motion/synthetic_gait.hpp"
#include "crbm/registry.hpp"
#include "harness.hpp"
#include "shared_data.hpp"

using namespace crbm;
namespace fs = std::filesystem;

namespace {

const char* const kSmall =
    "HIERARCHY\r\nROOT Hips\r\n{\r\n\tOFFSET 0 90 0\r\n\tCHANNELS 6 Xposition Yposition Zposition "
    "Yrotation Xrotation Zrotation\r\n"
    "\tJOINT Leg\r\n\t{\r\n\t\tOFFSET 10 -40 0\r\n\t\tCHANNELS 3 Xrotation Yrotation Zrotation\r\n"
    "\t\tEnd Site\r\n\t\t{\r\n\t\t\tOFFSET 0 -40 0\r\n\t\t}\r\n\t}\r\n"
    "\tJOINT Arm\r\n\t{\r\n\t\tOFFSET -10 40 0\r\n\t\tCHANNELS 1 Zrotation\r\n\t}\r\n}\r\n"
    "MOTION\r\nFrames: 2\r\nFrame Time: 0.0333333\r\n"
    "1 90 2 10 20 30 5 -5 45 15\r\n1.5 91 2.5 12 18 33 6 -4 44 -15\r\n";

// BVH -> features (float32, z-scored) -> BVH, then through BVH text once more: worst joint
// position error / height.
double round_trip_error(const Motion& m, int k, bool heading = false,
                        RootVelocity velocity = RootVelocity::kRoot) {
  double error = 0;
  const Motion back =
      parse_bvh(format_bvh(round_trip(m, k, &error, heading, velocity)), "round trip");
  const Motion reference = downsample(m, k);
  const auto a = world_positions(reference), b = world_positions(back);
  double lo = 1e300, hi = -1e300, worst = 0;
  for (std::size_t j = 0; j < m.skeleton.joints.size(); ++j) {
    lo = std::min(lo, a[j * 3 + 1]);
    hi = std::max(hi, a[j * 3 + 1]);
  }
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::fabs(a[i] - b[i]));
  return std::max(error, worst / (hi - lo));
}

}  // namespace

TEST_CASE("BVH: hierarchy, channel orders, End Sites, CRLF and tabs", "[core][motion][bvh]") {
  const Motion m = parse_bvh(kSmall, "small.bvh");
  REQUIRE(m.skeleton.joints.size() == 4);
  CHECK(m.skeleton.joint_count() == 3);
  CHECK(m.skeleton.channel_count == 10);
  CHECK(m.skeleton.joints[2].end_site);
  CHECK(m.skeleton.joints[2].name == "Leg_End");
  CHECK(m.skeleton.rotation_order(0) == "YXZ");
  CHECK(m.skeleton.rotation_order(1) == "XYZ");
  CHECK(m.skeleton.rotation_order(3) == "Z");
  CHECK(m.frames == 2);
  CHECK(m.fps() == Approx(30.0).epsilon(1e-5));
  CHECK(m.value(1, 9) == -15.0);
  // read -> write -> read gives the same numbers
  const Motion again = parse_bvh(format_bvh(m), "again");
  CHECK(again.values == m.values);
  CHECK(again.skeleton.joints.size() == m.skeleton.joints.size());
  CHECK(format_bvh(again) == format_bvh(m));
}

TEST_CASE("BVH: bad input gives FormatError with file and line", "[core][motion][bvh]") {
  const std::string good = kSmall;
  const auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {good.substr(0, good.rfind("1.5 ")), "ends after 1 of 2 frames"},
      {good.substr(0, good.find("}\r\nMOTION")), "hierarchy ends early"},
      {replace("CHANNELS 3 Xrotation", "CHANNELS 2 Xrotation"), "expected JOINT"},
      {replace("Frames: 2", "Frames: 3"), "ends after 2 of 3 frames"},
      {replace("Frames: 2", "Frames: 1"), "more frame rows"},
      {replace("Yrotation Xrotation Zrotation", "Yrotation Xrotation Wrotation"),
       "unknown channel 'Wrotation'"},
      {replace("5 -5 45 15", "5 -5 nan 15"), "small.bvh:24"},
      {replace("5 -5 45 15", "5 -5 1e12 15"), "absurd"},
      {replace("5 -5 45 15", "5 -5 45"), "has 9 values"},
      {replace("5 -5 45 15", "5 -5 45 15 16"), "has 11 values"},
      {"", "expected 'HIERARCHY'"},
      {"HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n",
       "no channels"},
      {std::string("\x7f"
                   "ELF\x02\x01\x01\0\0\0",
                   10),
       "binary data"},
      {replace("Frame Time: 0.0333333", "Frame Time: -1"), "Frame Time"},
      {replace("OFFSET 10 -40 0", "OFFSET 10 -40"), "expected a number"},
  };
  for (const auto& [text, message] : cases) {
    INFO("expecting: " << message);
    CHECK_THROWS_AS(parse_bvh(text, "small.bvh"), FormatError);
    CHECK_THROWS_WITH(parse_bvh(text, "small.bvh"),
                      Catch::Contains(message) && Catch::Contains("small.bvh"));
  }
  CHECK_THROWS_WITH(parse_bvh(replace("5 -5 45 15", "5 -5 45"), "small.bvh"),
                    Catch::Contains("small.bvh:24"));
}

TEST_CASE("rotations: Euler in every order, exponential maps, continuity through pi",
          "[core][motion]") {
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> angle(-170, 170), small(-80, 80);
  const std::vector<std::vector<int>> orders = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                                {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& axes : orders) {
    for (int i = 0; i < 200; ++i) {
      const std::vector<double> a = {angle(gen), small(gen), angle(gen)};
      const Mat3 r = euler_to_matrix(axes, a);
      const auto back = matrix_to_euler(r, axes);
      const Mat3 r2 = euler_to_matrix(axes, back);
      for (int k = 0; k < 9; ++k) REQUIRE(r2[k] == Approx(r[k]).margin(1e-9));
      const Mat3 r3 = exp_map(log_map(r));
      for (int k = 0; k < 9; ++k) REQUIRE(r3[k] == Approx(r[k]).margin(1e-9));
    }
  }
  // A rotation about a fixed axis sweeping through pi: the exp map stays continuous.
  Vec3 previous = log_map(axis_rotation(1, 170));
  for (double deg = 171; deg < 200; deg += 1) {
    const Vec3 w = closest_exp_map(log_map(axis_rotation(1, deg)), previous);
    CHECK(std::fabs(w[1] - previous[1]) < 0.02);
    previous = w;
  }
  CHECK(previous[1] == Approx(199 * 3.14159265358979 / 180).margin(1e-6));
}

TEST_CASE("forward kinematics places joints from offsets and channels", "[core][motion]") {
  const Motion m = parse_bvh(kSmall, "small.bvh");
  Motion zero = m;
  std::fill(zero.values.begin(), zero.values.end(), 0.0);
  const auto w = world_positions(zero);
  CHECK(w[0 * 3 + 1] == 0.0);  // Hips at its position channels (0, 0, 0), not its offset
  CHECK(w[1 * 3 + 0] == 10.0);
  CHECK(w[2 * 3 + 1] == -80.0);  // the End Site below the leg
  zero.values[3 + 1] = 90;       // Hips Xrotation = 90: the leg's End Site swings to +-Z
  const auto w2 = world_positions(zero);
  CHECK(std::fabs(w2[2 * 3 + 2]) == Approx(80.0));
}

TEST_CASE("features round-trip on the synthetic gaits and the small file",
          "[core][motion][features]") {
  for (const bool heading : {false, true}) {
    INFO("the body root's children in the heading frame: " << heading);
    CHECK(round_trip_error(parse_bvh(kSmall, "small"), 1, heading) < 1e-6);
    for (int s = 0; s < 5; ++s) {
      INFO("style " << synthetic_gait_styles()[static_cast<std::size_t>(s)]);
      const Motion m = synthetic_gait(s, 240, 5);
      CHECK(round_trip_error(m, 1, heading) < 1e-5);
      CHECK(round_trip_error(m, 2, heading) < 1e-5);
      CHECK(round_trip_error(m, 1, heading, RootVelocity::kFoot) < 1e-5);
      CHECK(round_trip_error(m, 2, heading, RootVelocity::kFoot) < 1e-5);
    }
  }
}

TEST_CASE("the feet's ground velocity: the foot that carries the body moves as its features say",
          "[core][motion][features]") {
  const Motion walk = synthetic_gait(0, 120, 3);
  std::vector<int> feet;  // the joints that can carry the body: ankles, toes, tips
  std::map<int, int> leg_of;
  for (const CleanedLeg& leg : cleanup_legs(walk.skeleton)) {
    for (int j : {leg.ankle, leg.toe, leg.tip}) {
      if (j < 0) continue;
      feet.push_back(j);
      leg_of[j] = leg.ankle;
    }
  }
  REQUIRE(feet.size() >= 4);
  // Every feature but the ground velocity pushed about at random, as a model's errors would.
  // Per frame, how far the foot joint that carries the body (the anchor advance() reports; with
  // the root's velocity, the lowest foot joint) moves on the ground, against the velocity
  // features' move: the largest difference over the clip, in the skeleton's unit.
  const auto worst_mismatch = [&](RootVelocity velocity, std::set<int>* anchors) {
    const FeaturePipeline p(walk.skeleton, 1, -1, false, velocity);
    CHECK(p.root_velocity() == velocity);
    RootOrigin origin;
    std::vector<double> raw = p.raw_features(walk, &origin);
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.03);
    const auto d = static_cast<std::size_t>(p.raw_dim());
    for (std::size_t i = 0; i < raw.size(); ++i)
      if (i % d > 1 && i % d != 3) raw[i] += noise(rng);  // not forward, lateral or turn
    const Motion m = p.to_motion(raw, walk.frames, origin, walk.frame_time);
    const auto pos = world_positions(m);
    const std::size_t nj = m.skeleton.joints.size();
    double worst = 0;
    RootOrigin at = origin;
    for (std::size_t f = 0; f + 1 < static_cast<std::size_t>(m.frames); ++f) {
      at = p.advance(at, raw.data() + f * d);
      int carrier = at.anchor;
      if (velocity == RootVelocity::kRoot) {
        carrier = feet[0];
        for (int j : feet)
          if (pos[(f * nj + std::size_t(j)) * 3 + 1] < pos[(f * nj + std::size_t(carrier)) * 3 + 1])
            carrier = j;
      }
      REQUIRE(std::find(feet.begin(), feet.end(), carrier) != feet.end());
      anchors->insert(carrier);
      const std::size_t a = (f * nj + std::size_t(carrier)) * 3, b = a + nj * 3;
      const double move = std::hypot(pos[b] - pos[a], pos[b + 2] - pos[a + 2]);
      worst = std::max(worst, std::fabs(move - std::hypot(raw[f * d], raw[f * d + 1])));
    }
    return worst;
  };
  std::set<int> foot_anchors, root_lowest;
  CHECK(worst_mismatch(RootVelocity::kFoot, &foot_anchors) < 1e-9);
  CHECK(worst_mismatch(RootVelocity::kRoot, &root_lowest) > 0.1);  // the legs' noise slides it
  std::set<int> legs;  // both feet carry the body in turn
  for (int j : foot_anchors) legs.insert(leg_of.at(j));
  CHECK(legs.size() == 2);
  // A model file keeps the choice; a skeleton without legs cannot have it.
  FeaturePipeline fitted(walk.skeleton, 1, -1, false, RootVelocity::kFoot);
  fitted.fit({fitted.raw_features(walk)});
  const auto md = fitted.to_metadata();
  CHECK(md.at("crbm.features.root_velocity") == "foot");
  CHECK(FeaturePipeline::from_metadata(md, "t").root_velocity() == RootVelocity::kFoot);
  auto no_key = md;
  no_key.erase("crbm.features.root_velocity");
  CHECK(FeaturePipeline::from_metadata(no_key, "t").root_velocity() == RootVelocity::kRoot);
  auto bad = md;
  bad["crbm.features.root_velocity"] = "hand";
  CHECK_THROWS_WITH(FeaturePipeline::from_metadata(bad, "t"),
                    Catch::Contains("not one of: root, foot"));
  CHECK_THROWS_AS(parse_root_velocity("feet"), InvalidArgument);
  CHECK_THROWS_WITH(
      FeaturePipeline(parse_bvh(kSmall, "small").skeleton, 1, -1, false, RootVelocity::kFoot),
      Catch::Contains("the feet's ground velocity needs legs"));
}

TEST_CASE("the body root's children in the heading frame: the root's tilt leaves them be",
          "[core][motion][features]") {
  // Two frames alike but for the body root's tilt (its heading stays 10 degrees): measured
  // relative to the root (the releases'), the leg's features change with the tilt; in the heading
  // frame they stay, as the leg's world rotation does.
  Motion tilted = parse_bvh(kSmall, "small");
  const auto at = [&](int frame, int channel) -> double& {
    return tilted.values[static_cast<std::size_t>(frame * tilted.skeleton.channel_count + channel)];
  };
  // Hips: Xposition Yposition Zposition Yrotation Xrotation Zrotation; Leg: X, Y, Z rotations.
  for (int f = 0; f < 2; ++f) {
    at(f, 3) = 10;
    at(f, 4) = f == 0 ? 20 : 30;
    at(f, 5) = 0;
  }
  const auto leg0 = euler_to_matrix({0, 1, 2}, {at(0, 6), at(0, 7), at(0, 8)});
  const auto root = [&](int f) {
    return euler_to_matrix({1, 0, 2}, {at(f, 3), at(f, 4), at(f, 5)});
  };
  const auto leg1 = matrix_to_euler(mat_mul(transpose(root(1)), mat_mul(root(0), leg0)), {0, 1, 2});
  for (int i = 0; i < 3; ++i) at(1, 6 + i) = leg1[static_cast<std::size_t>(i)];
  const FeaturePipeline local(tilted.skeleton, 1, 0, false), heading(tilted.skeleton, 1, 0, true);
  CHECK_FALSE(local.children_in_heading_frame());
  CHECK(heading.children_in_heading_frame());
  const auto leg_change = [&](const FeaturePipeline& p) {
    const auto raw = p.raw_features(tilted);
    const auto d = static_cast<std::size_t>(p.raw_dim());
    double change = 0;
    for (std::size_t i = 0; i < d; ++i) {
      const std::string& name = p.raw_names()[i];
      if (name.rfind("Leg.e", 0) == 0) change = std::max(change, std::fabs(raw[d + i] - raw[i]));
    }
    return change;
  };
  CHECK(leg_change(local) > 0.1);  // 10 degrees are 0.17 rad
  CHECK(leg_change(heading) < 1e-9);
  // Both ways back give the clip again, and a model file keeps the choice.
  for (const FeaturePipeline* p : {&local, &heading}) {
    RootOrigin origin;
    const auto raw = p->raw_features(tilted, &origin);
    const Motion back = p->to_motion(raw, 2, origin, tilted.frame_time);
    const auto a = world_positions(tilted), b = world_positions(back);
    double worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::fabs(a[i] - b[i]));
    CHECK(worst < 1e-9);
  }
  FeaturePipeline fitted(tilted.skeleton, 1, 0, true);
  fitted.fit({fitted.raw_features(tilted)});
  const auto md = fitted.to_metadata();
  CHECK(md.at("crbm.features.root_children") == "heading");
  CHECK(FeaturePipeline::from_metadata(md, "t").children_in_heading_frame());
  auto no_key = md;
  no_key.erase("crbm.features.root_children");
  CHECK_FALSE(FeaturePipeline::from_metadata(no_key, "t").children_in_heading_frame());
  auto bad = md;
  bad["crbm.features.root_children"] = "sideways";
  CHECK_THROWS_WITH(FeaturePipeline::from_metadata(bad, "t"),
                    Catch::Contains("not local or heading"));
}

TEST_CASE("the kinematic feature scale: weights by how far a feature moves the body",
          "[core][motion][features]") {
  CHECK(parse_feature_scale("unit") == FeatureScale::kUnit);
  CHECK(parse_feature_scale("kinematic") == FeatureScale::kKinematic);
  CHECK(feature_scale_name(FeatureScale::kKinematic) == "kinematic");
  CHECK_THROWS_WITH(parse_feature_scale("joint"), Catch::Contains("not one of: unit, kinematic"));
  std::vector<Motion> takes;
  for (int s = 0; s < 5; ++s) takes.push_back(synthetic_gait(s, 240, 5));
  FeaturePipeline unit(takes[0].skeleton), kin(takes[0].skeleton);
  unit.set_reference(takes[0]);
  kin.set_reference(takes[0]);
  std::vector<std::vector<double>> raws;
  for (const auto& m : takes) raws.push_back(unit.raw_features(m));
  unit.fit(raws);
  kin.fit(raws, FeatureScale::kKinematic);
  CHECK(unit.feature_scale() == FeatureScale::kUnit);
  REQUIRE(kin.feature_scale() == FeatureScale::kKinematic);
  REQUIRE(kin.kept() == unit.kept());
  // Each kinematic feature is its z-score times its weight: over the training frames its
  // variance is the weight squared.
  const auto d = static_cast<std::size_t>(kin.dim());
  std::vector<double> sum(d, 0), sq(d, 0), usq(d, 0);
  double frames = 0;
  for (const auto& r : raws) {
    const auto a = kin.normalize(r), u = unit.normalize(r);
    for (std::size_t i = 0; i < a.size(); ++i) {
      sum[i % d] += a[i];
      sq[i % d] += double(a[i]) * a[i];
      usq[i % d] += double(u[i]) * u[i];
    }
    frames += double(a.size() / d);
  }
  std::vector<double> w(d);
  double mean_square = 0;
  for (std::size_t i = 0; i < d; ++i) {
    CHECK(std::fabs(sum[i] / frames) < 1e-4);                 // still centred
    CHECK(usq[i] / (frames - 1) == Approx(1).epsilon(1e-4));  // unit: z-scores
    w[i] = std::sqrt(sq[i] / (frames - 1));
    mean_square += w[i] * w[i] / double(d);
  }
  CHECK(mean_square == Approx(1).epsilon(1e-4));  // the total variance stays the dimension
  const auto largest = [&](const std::string& joint) {
    double best = 0;
    for (std::size_t i = 0; i < d; ++i) {
      const std::string& name = kin.raw_names()[static_cast<std::size_t>(kin.kept()[i])];
      if (name.rfind(joint + ".", 0) == 0) best = std::max(best, w[i]);
    }
    return best;
  };
  // A thigh swings the whole leg; a foot moves only its toe, the head only its own end.
  CHECK(largest("LeftUpperLeg") > 2 * largest("LeftFoot"));
  CHECK(largest("LeftUpperLeg") > 2 * largest("Head"));
  CHECK(largest("LeftUpperLeg") > largest("LeftLowerLeg"));
  // Floored at a quarter of the RMS weight (before the last rescaling, which is at most 3%).
  for (double x : w) CHECK(x > 0.24);
  // The way back is exact, and a model file keeps the scale.
  RootOrigin origin;
  const auto raw = kin.raw_features(takes[3], &origin);
  const Motion back = kin.to_motion(kin.denormalize(kin.normalize(raw)), takes[3].frames, origin,
                                    takes[3].frame_time);
  const auto a = world_positions(takes[3]), b = world_positions(back);
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::fabs(a[i] - b[i]));
  CHECK(worst < 1e-3);  // float32 features of a 190 cm figure
  const auto md = kin.to_metadata();
  CHECK(md.at("crbm.features.scale") == "kinematic");
  CHECK(unit.to_metadata().count("crbm.features.scale") == 0);
  const FeaturePipeline loaded = FeaturePipeline::from_metadata(md, "t");
  CHECK(loaded.feature_scale() == FeatureScale::kKinematic);
  CHECK(loaded.normalize(raw) == kin.normalize(raw));
  auto bad = md;
  bad["crbm.features.scale"] = "sideways";
  CHECK_THROWS_WITH(FeaturePipeline::from_metadata(bad, "t"),
                    Catch::Contains("crbm.features.scale") && Catch::Contains("unit, kinematic"));
}

TEST_CASE("features round-trip within 1e-3 of the skeleton's height on every BVH set",
          "[core][motion][features][data][slow]") {
  const std::string root = shared_data_dir();
  if (!fs::is_directory(root)) {
    WARN("CRBM_SKIP: " << root << " not found");
    return;
  }
  struct Set {
    const char* folder;
    int downsample;
  };
  for (const Set set : {Set{"bandai2-walk", 1}, Set{"bandai1-walk", 1}, Set{"xia-style-bvh", 4},
                        Set{"cmu131-bvh", 4}, Set{"pymo-bvh", 4}}) {
    const fs::path dir = fs::path(root) / set.folder;
    REQUIRE(fs::is_directory(dir));
    double worst = 0, foot_worst = 0;
    int files = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().extension() != ".bvh") continue;
      const Motion m = read_bvh(e.path().string());
      worst = std::max(worst, round_trip_error(m, set.downsample));
      worst = std::max(worst, round_trip_error(m, set.downsample, true));
      foot_worst =
          std::max(foot_worst, round_trip_error(m, set.downsample, false, RootVelocity::kFoot));
      ++files;
    }
    INFO(set.folder << ": " << files << " files, worst error " << worst << " of the height ("
                    << foot_worst << " with the feet's ground velocity)");
    CHECK(files > 0);
    CHECK(worst < 1e-3);
    CHECK(foot_worst < 1e-3);
  }
}

TEST_CASE("smoothing a clip: a low pass over its features, the walk kept",
          "[core][motion][features]") {
  const Motion walk = synthetic_gait(0, 240, 5);
  CHECK(smooth_motion(walk, 0).values == walk.values);
  CHECK_THROWS_WITH(smooth_motion(walk, -0.1), Catch::Contains("must be finite and >= 0 seconds"));
  CHECK_THROWS_WITH(smooth_motion(walk, std::nan("")), Catch::Contains("must be finite"));
  CHECK_THROWS_WITH(smooth_motion(walk, 1e9), Catch::Contains("is longer than the clip (8 s)"));
  // Jitter of +-2 degrees from frame to frame on a leg joint: a sigma of one frame takes most of
  // it out, and the walk (its path, its start) stays.
  Motion noisy = walk;
  int channel = -1;
  for (const Joint& j : walk.skeleton.joints) {
    if (j.parent < 0 || j.channels.empty() || j.name.find("LowerLeg") == std::string::npos)
      continue;
    for (std::size_t c = 0; c < j.channels.size() && channel < 0; ++c)
      if (is_rotation(j.channels[c])) channel = j.first_channel + static_cast<int>(c);
  }
  REQUIRE(channel >= 0);
  const int channels = walk.skeleton.channel_count;
  for (std::int64_t f = 0; f < walk.frames; ++f)
    noisy.values[static_cast<std::size_t>(f * channels + channel)] += f % 2 ? 2.0 : -2.0;
  const Motion smooth = smooth_motion(noisy, walk.frame_time);
  REQUIRE(smooth.frames == walk.frames);
  const auto roughness = [&](const Motion& m) {  // mean |second difference| of the channel
    double sum = 0;
    for (std::int64_t f = 1; f + 1 < m.frames; ++f)
      sum += std::fabs(m.value(f + 1, channel) - 2 * m.value(f, channel) + m.value(f - 1, channel));
    return sum / static_cast<double>(m.frames - 2);
  };
  INFO("roughness: walk " << roughness(walk) << ", noisy " << roughness(noisy) << ", smoothed "
                          << roughness(smooth));
  CHECK(roughness(smooth) < 0.25 * roughness(noisy));
  const auto path = [](const Motion& m) {  // the root's ground path: length and start
    const auto p = world_positions(m);
    const std::size_t stride = p.size() / static_cast<std::size_t>(m.frames);
    double length = 0;
    for (std::size_t f = 1; f < static_cast<std::size_t>(m.frames); ++f)
      length += std::hypot(p[f * stride] - p[(f - 1) * stride],
                           p[f * stride + 2] - p[(f - 1) * stride + 2]);
    return std::array<double, 3>{length, p[0], p[2]};
  };
  const auto a = path(walk), b = path(smooth);
  CHECK(b[0] == Approx(a[0]).epsilon(0.01));
  CHECK(b[1] == Approx(a[1]).margin(1e-9));
  CHECK(b[2] == Approx(a[2]).margin(1e-9));
}

TEST_CASE("the synthetic gait set is deterministic and its styles differ", "[core][motion]") {
  const Motion a = synthetic_gait(1, 100, 9), b = synthetic_gait(1, 100, 9),
               c = synthetic_gait(1, 100, 10);
  CHECK(a.values == b.values);
  CHECK(a.values != c.values);
  // Walking speed (root displacement per second) differs between brisk and tired.
  const auto speed = [](const Motion& m) {
    const double dx = m.value(m.frames - 1, 0) - m.value(0, 0),
                 dz = m.value(m.frames - 1, 2) - m.value(0, 2);
    return std::sqrt(dx * dx + dz * dz) / ((m.frames - 1) * m.frame_time);
  };
  CHECK(speed(synthetic_gait(1, 200, 1)) > 2.0 * speed(synthetic_gait(2, 200, 1)));
  const MotionDataset d = synthetic_gait_dataset(2, 120, 3);
  CHECK(d.styles == synthetic_gait_styles());
  CHECK(d.takes.size() == 10);
  const auto seqs = d.sequences();
  CHECK(seqs[0].label_dim == 5);
  CHECK(seqs[0].dim == d.pipeline.dim());
  // Split by take: the second take of every style held out.
  const auto [train, test] =
      d.split([](const Take& t) { return t.name.find("_2.bvh") != std::string::npos; });
  CHECK(train.takes.size() == 5);
  CHECK(test.takes.size() == 5);
  CHECK(test.styles == d.styles);
  CHECK(test.sequences()[0].frames == seqs[1].frames);
  // The body root's features: the kept dimensions whose raw names are the root's six.
  const FeaturePipeline& p = d.pipeline;
  const std::string root = p.skeleton().joints[static_cast<std::size_t>(p.body_root())].name + ".";
  const std::vector<int> root_dims = p.root_dims();
  CHECK(!root_dims.empty());
  for (std::int64_t i = 0; i < p.dim(); ++i) {
    const std::string& name =
        p.raw_names()[static_cast<std::size_t>(p.kept()[static_cast<std::size_t>(i)])];
    INFO(name);
    const bool is_root = std::find(root_dims.begin(), root_dims.end(), i) != root_dims.end();
    CHECK(is_root == (name.rfind(root, 0) == 0 && p.kept()[static_cast<std::size_t>(i)] < 6));
  }
  // Of those, the levels measured against gravity: the height and the two tilts.
  std::vector<std::string> levels;
  for (int i : p.root_level_dims())
    levels.push_back(
        p.raw_names()[static_cast<std::size_t>(p.kept()[static_cast<std::size_t>(i)])]);
  CHECK(levels == std::vector<std::string>{root + "height", root + "tilt_x", root + "tilt_z"});
}

TEST_CASE("blends of two styles' takes for training: phase-aligned gait cycles, labelled halfway",
          "[core][motion][dataset]") {
  // The synthetic walk's cadence is steady: its left foot comes down at even intervals.
  const Motion walk = synthetic_gait(0, 300, 1);
  const std::vector<std::int64_t> starts = gait_cycle_starts(walk);
  REQUIRE(starts.size() >= 4);
  const double period =
      double(starts.back() - starts.front()) / static_cast<double>(starts.size() - 1);
  for (std::size_t i = 0; i + 1 < starts.size(); ++i)
    CHECK(std::fabs(double(starts[i + 1] - starts[i]) - period) <= 0.1 * period);
  CHECK(period > 10);  // a gait cycle, not the contact detector's flicker
  CHECK_THROWS_WITH(gait_cycle_starts(parse_bvh(kSmall, "small.bvh")),
                    Catch::Contains("no joint is named like an ankle"));

  // One take under two style names: its blend is its own frames from its first cycle start to
  // its last, exactly, labelled halfway.
  std::vector<Take> twice(2);
  twice[0].name = "a.bvh";
  twice[0].style = 0;
  twice[0].motion = walk;
  twice[1] = twice[0];
  twice[1].name = "b.bvh";
  twice[1].style = 1;
  const MotionDataset same = make_motion_dataset(twice, {"a", "b"});
  const std::vector<HostSequence> own = same.sequences();
  const std::vector<HostSequence> one = same.blended_sequences(own);
  REQUIRE(one.size() == 1);
  CHECK(one[0].name == "blend a.bvh + b.bvh");
  const std::int64_t d = own[0].dim;
  CHECK(one[0].rows == starts.back() - starts.front());
  CHECK(one[0].frames == std::vector<float>(own[0].frames.begin() + starts.front() * d,
                                            own[0].frames.begin() + starts.back() * d));
  CHECK(one[0].labels == std::vector<float>(static_cast<std::size_t>(2 * one[0].rows), 0.5f));

  // Five styles, two takes each: one blend per pair, from the (p mod 2)-th takes, each cycle
  // the rounded mean of the two takes' cycle lengths, and its ground speed between theirs.
  const MotionDataset set = synthetic_gait_dataset(2, 240, 3);
  const std::vector<HostSequence> seqs = set.sequences();
  const std::vector<HostSequence> blends = set.blended_sequences(seqs);
  REQUIRE(blends.size() == 10);
  const FeaturePipeline& p = set.pipeline;
  const std::string root = p.skeleton().joints[static_cast<std::size_t>(p.body_root())].name;
  const auto raw_dim = [&](const std::string& name) {
    const auto k = static_cast<std::size_t>(
        std::find(p.raw_names().begin(), p.raw_names().end(), name) - p.raw_names().begin());
    REQUIRE(k < p.raw_names().size());
    return k;
  };
  const std::size_t forward = raw_dim(root + ".forward"), lateral = raw_dim(root + ".lateral");
  const auto speed = [&](const HostSequence& q) {  // the root's mean ground move per frame
    const std::vector<double> raw = p.denormalize(q.frames);
    double sum = 0;
    for (std::int64_t f = 0; f < q.rows; ++f) {
      const std::size_t row = static_cast<std::size_t>(f) * p.raw_names().size();
      sum += std::hypot(raw[row + forward], raw[row + lateral]);
    }
    return sum / static_cast<double>(q.rows);
  };
  std::size_t pair = 0;
  for (int a = 0; a < 5; ++a) {
    for (int b = a + 1; b < 5; ++b, ++pair) {
      const std::size_t ia = static_cast<std::size_t>(2 * a) + pair % 2,
                        ib = static_cast<std::size_t>(2 * b) + pair % 2;
      INFO(set.takes[ia].name << " + " << set.takes[ib].name);
      REQUIRE(set.takes[ia].style == a);
      REQUIRE(set.takes[ib].style == b);
      const HostSequence& s = blends[pair];
      CHECK(s.name == "blend " + set.takes[ia].name + " + " + set.takes[ib].name);
      const auto sa = gait_cycle_starts(set.takes[ia].motion),
                 sb = gait_cycle_starts(set.takes[ib].motion);
      std::int64_t rows = 0;
      for (std::size_t c = 0; c + 1 < std::min(sa.size(), sb.size()); ++c)
        rows += std::lround(0.5 * double(sa[c + 1] - sa[c]) + 0.5 * double(sb[c + 1] - sb[c]));
      CHECK(s.rows == rows);
      CHECK(s.frames.size() == static_cast<std::size_t>(s.rows * d));
      REQUIRE(s.labels.size() == static_cast<std::size_t>(s.rows * 5));
      for (std::int64_t f = 0; f < s.rows; f += 17) {
        for (int l = 0; l < 5; ++l)
          CHECK(s.labels[static_cast<std::size_t>(f * 5 + l)] == (l == a || l == b ? 0.5f : 0.0f));
      }
      const double va = speed(seqs[ia]), vb = speed(seqs[ib]), v = speed(s);
      INFO("speeds " << va << ", " << vb << ", blend " << v);
      if (std::fabs(va - vb) > 0.2 * std::max(std::fabs(va), std::fabs(vb))) {
        const double at = (v - va) / (vb - va);
        CHECK(at > 0.25);
        CHECK(at < 0.75);
      }
    }
  }
  CHECK_THROWS_WITH(set.blended_sequences({seqs[0]}), Catch::Contains("1 sequences for 10 takes"));
  std::vector<Take> alone(1, twice[0]);
  CHECK_THROWS_WITH(make_motion_dataset(alone, {"a"}).blended_sequences(own),
                    Catch::Contains("at least two styles"));
}

TEST_CASE("datasets: labels from labels.csv, JSON, a pattern or given, and balancing",
          "[core][motion][dataset]") {
  const test::TempDir tmp("dataset");
  const fs::path dir = tmp.path();
  const auto write = [&](const std::string& name, int style, std::int64_t frames) {
    write_bvh((dir / name).string(), synthetic_gait(style, frames, 1));
  };
  write("walk_fast_001.bvh", 1, 60);
  write("walk_slow_001.bvh", 2, 120);
  write("walk_slow_002.bvh", 2, 120);
  DatasetOptions by_pattern;
  by_pattern.pattern = "walk_([a-z]+)_";
  MotionDataset d = load_motion_dataset({dir.string()}, by_pattern);
  CHECK(d.styles == std::vector<std::string>{"fast", "slow"});
  CHECK(d.takes[0].style == 0);
  CHECK(d.frames_per_style() == std::vector<std::int64_t>{60, 240});
  // Balancing repeats the rarer style's takes.
  const auto frames = d.balanced_frames(d.sequences(), 4);
  std::int64_t fast = 0, slow = 0;
  for (auto f : frames) (f < 60 ? fast : slow) += 1;
  CHECK(fast == 4 * 56);
  CHECK(slow == 2 * 116);
  // labels.csv beats the pattern; JSON beside a file.
  std::ofstream(dir / "labels.csv")
      << "file,style\nwalk_fast_001.bvh,quick\nwalk_slow_001.bvh,lazy\nwalk_slow_002.bvh,lazy\n";
  d = load_motion_dataset({dir.string()}, by_pattern);
  CHECK(d.styles == std::vector<std::string>{"lazy", "quick"});
  fs::remove(dir / "labels.csv");
  std::ofstream(dir / "walk_fast_001.json") << "{\"style\": 1}";
  std::ofstream(dir / "style_label.txt") << "a\nb\n";
  DatasetOptions given;
  given.given = {{"walk_slow_001.bvh", "b"}, {"walk_slow_002.bvh", "a"}};
  d = load_motion_dataset({dir.string()}, given);
  CHECK(d.takes[0].style == 1);  // walk_fast_001 -> JSON index 1 -> "b"
  // Partly labelled: an error naming the file.
  fs::remove(dir / "walk_fast_001.json");
  CHECK_THROWS_WITH(load_motion_dataset({dir.string()}, given),
                    Catch::Contains("walk_fast_001.bvh") && Catch::Contains("no style label"));
  // Another skeleton in the same dataset.
  std::ofstream(dir / "other.bvh") << kSmall;
  CHECK_THROWS_WITH(load_motion_dataset({dir.string()}, DatasetOptions{}),
                    Catch::Contains("skeleton"));
  CHECK_THROWS_WITH(load_motion_dataset({(dir / "nope").string()}, DatasetOptions{}),
                    Catch::Contains("neither a BVH file nor a folder"));
}

TEST_CASE("largest joint steps: world positions, or relative to a joint", "[core][motion]") {
  Motion m = parse_bvh(kSmall, "small.bvh");
  const auto world = largest_joint_steps(m);
  const auto relative = largest_joint_steps(m, 0);
  REQUIRE(world.size() == static_cast<std::size_t>(m.frames - 1));
  REQUIRE(relative.size() == world.size());
  // Moving the root 10 units further along x every frame adds to every world step (the root
  // moves more than the limbs swing here) but leaves the root-relative ones alone.
  const std::size_t channels = m.values.size() / static_cast<std::size_t>(m.frames);
  for (std::int64_t f = 0; f < m.frames; ++f)
    m.values[static_cast<std::size_t>(f) * channels] += 10.0 * double(f);
  const auto moved = largest_joint_steps(m);
  const auto moved_relative = largest_joint_steps(m, 0);
  for (std::size_t i = 0; i < world.size(); ++i) {
    CHECK(moved[i] > world[i] + 5);
    CHECK(moved_relative[i] == Approx(relative[i]).margin(1e-9));
  }
  CHECK_THROWS_AS(largest_joint_steps(m, 99), InvalidArgument);
}
