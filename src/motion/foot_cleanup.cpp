// Foot clean-up: contacts from height and speed, pinned targets, analytic two-joint IK
// (docs/motion.md, "Foot clean-up").
#include "crbm/motion/foot_cleanup.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "crbm/error.hpp"
#include "crbm/files.hpp"
#include "crbm/motion/features.hpp"
#include "crbm/motion/kinematics.hpp"
#include "crbm/text.hpp"

namespace crbm {
namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// The smallest rotation taking the direction of a to that of b.
Mat3 rotation_between(const Vec3& a, const Vec3& b) {
  const double na = norm(a), nb = norm(b);
  if (na == 0 || nb == 0) return {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const Vec3 u = scale(a, 1 / na), v = scale(b, 1 / nb);
  Vec3 axis = cross(u, v);
  const double s = norm(axis), c = std::clamp(dot(u, v), -1.0, 1.0);
  if (s < 1e-12) {
    if (c > 0) return {1, 0, 0, 0, 1, 0, 0, 0, 1};
    // Opposite: half a turn about any axis perpendicular to u.
    axis = std::fabs(u[0]) < 0.9 ? cross(u, {1, 0, 0}) : cross(u, {0, 1, 0});
    const double n = norm(axis);
    return exp_map(scale(axis, 3.14159265358979323846 / n));
  }
  return exp_map(scale(axis, std::atan2(s, c) / s));
}

// Angles nearest to `previous` (a multiple of 360 degrees apart from `angles`).
void unwrap_near(std::vector<double>& angles, const std::vector<double>& previous) {
  for (std::size_t i = 0; i < angles.size(); ++i) {
    angles[i] += 360.0 * std::round((previous[i] - angles[i]) / 360.0);
  }
}

// Contacts: the stretches during which a joint stays low (gaps shorter than `min_frames`
// bridged) that hold at least `min_frames` frames where it is also slow. A contact so lasts from
// touching down to lifting off, and sliding while low is inside it.
std::vector<FootContact> contact_runs(const std::vector<bool>& low, const std::vector<bool>& slow,
                                      int min_frames, int joint) {
  const auto n = static_cast<std::int64_t>(low.size());
  std::vector<FootContact> runs;
  for (std::int64_t f = 0; f < n;) {
    if (!low[static_cast<std::size_t>(f)]) {
      ++f;
      continue;
    }
    std::int64_t e = f;
    while (e < n && low[static_cast<std::size_t>(e)]) ++e;
    if (!runs.empty() && f - runs.back().end < min_frames) {
      runs.back().end = e;
    } else {
      runs.push_back({f, e, joint});
    }
    f = e;
  }
  runs.erase(std::remove_if(runs.begin(), runs.end(),
                            [&](const FootContact& c) {
                              std::int64_t still = 0;
                              for (std::int64_t f = c.begin; f < c.end; ++f)
                                still += slow[static_cast<std::size_t>(f)] ? 1 : 0;
                              return still < min_frames;
                            }),
             runs.end());
  return runs;
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

}  // namespace

bool named_like_ankle(const std::string& name) {
  const std::string n = lower(name);
  return n.find("foot") != std::string::npos || n.find("ankle") != std::string::npos;
}

std::vector<CleanedLeg> cleanup_legs(const Skeleton& skeleton,
                                     const std::vector<std::string>& ankles) {
  const auto& js = skeleton.joints;
  std::vector<int> chosen;
  if (!ankles.empty()) {
    for (const auto& name : ankles) {
      const int j = skeleton.find(name);
      if (j < 0) throw InvalidArgument("--ankles: '" + name + "' is not a joint of the skeleton");
      chosen.push_back(j);
    }
  } else {
    for (std::size_t j = 0; j < js.size(); ++j) {
      if (js[j].end_site || !named_like_ankle(js[j].name)) continue;
      bool above = false;  // a foot-named joint higher in the chain (e.g. "Ankle" above "Foot")
      for (int p = js[j].parent; p >= 0; p = js[static_cast<std::size_t>(p)].parent) {
        above = above || named_like_ankle(js[static_cast<std::size_t>(p)].name);
      }
      if (!above) chosen.push_back(static_cast<int>(j));
    }
    if (chosen.empty()) {
      throw InvalidArgument(
          "no joint is named like an ankle (Foot, Ankle): give --ankles NAME,... from: " +
          join_list(js, ", ", [](const auto& j) { return j.name; }));
    }
  }
  const auto first_child = [&](int parent) {
    for (std::size_t c = 0; c < js.size(); ++c) {
      if (js[c].parent == parent) return static_cast<int>(c);
    }
    return -1;
  };
  const auto rotations = [&](int joint) {
    int count = 0;
    for (Channel c : js[static_cast<std::size_t>(joint)].channels) count += is_rotation(c) ? 1 : 0;
    return count;
  };
  std::vector<CleanedLeg> legs;
  for (int a : chosen) {
    const Joint& ankle = js[static_cast<std::size_t>(a)];
    CleanedLeg leg;
    leg.ankle = a;
    leg.knee = ankle.parent;
    leg.hip = leg.knee >= 0 ? js[static_cast<std::size_t>(leg.knee)].parent : -1;
    leg.toe = first_child(a);
    if (leg.hip < 0 || leg.toe < 0) {
      throw InvalidArgument(
          "ankle '" + ankle.name +
          "' needs a knee (its parent), a hip (the knee's parent) and a toe (a child)");
    }
    if (rotations(leg.toe) == 3) leg.tip = first_child(leg.toe);
    for (int j : {leg.hip, leg.knee, leg.ankle}) {
      if (rotations(j) != 3) {
        throw InvalidArgument("the foot clean-up bends '" + js[static_cast<std::size_t>(j)].name +
                              "', which has " + std::to_string(rotations(j)) +
                              " rotation channels: it needs 3");
      }
    }
    legs.push_back(leg);
  }
  return legs;
}

Motion clean_feet(const Motion& motion, const FootCleanupOptions& o, FootCleanupReport* report) {
  std::vector<CleanedLeg> legs = cleanup_legs(motion.skeleton, o.ankles);
  if (motion.frames < 4)
    throw InvalidArgument("the foot clean-up needs at least 4 frames, got " +
                          std::to_string(motion.frames));
  for (double v : motion.values) {
    if (!std::isfinite(v))
      throw InvalidArgument("the clip has values that are not finite: nothing to clean up");
  }
  if (!(o.height_fraction > 0) || !(o.speed_fraction > 0) || !(o.floor_window > 0) ||
      !(o.max_slide > 0) || !(o.min_contact >= 0) || !(o.blend >= 0)) {
    throw InvalidArgument(
        "foot clean-up: the height and speed fractions, the largest slide and the floor window "
        "must be > 0, "
        "the shortest contact and the blend >= 0 seconds");
  }
  if (!(motion.frame_time > 0) || !std::isfinite(motion.frame_time)) {
    throw InvalidArgument("the foot clean-up needs a positive frame time, got " +
                          std::to_string(motion.frame_time));
  }
  // Seconds to frames, at most the clip's length.
  const auto frames_of = [&](double seconds) {
    return static_cast<int>(std::min<double>(static_cast<double>(motion.frames),
                                             std::round(seconds / motion.frame_time)));
  };
  const int min_contact_frames = std::max(1, frames_of(o.min_contact));
  const Skeleton& sk = motion.skeleton;
  const std::size_t nj = sk.joints.size();
  const std::int64_t n = motion.frames;
  const std::vector<double> pos = world_positions(motion);
  const auto at = [&](std::int64_t f, int j) {
    const std::size_t b = (static_cast<std::size_t>(f) * nj + static_cast<std::size_t>(j)) * 3;
    return Vec3{pos[b], pos[b + 1], pos[b + 2]};
  };
  std::vector<int> ankles;
  for (const auto& leg : legs) ankles.push_back(leg.ankle);
  const BodyFrame body = body_frame(motion, pos, FeaturePipeline::choose_body_root(motion), ankles);
  const int up = body.up_axis, h1 = (up + 1) % 3, h2 = (up + 2) % 3;
  const double height_limit = o.height_fraction * body.standing_height;
  const double speed_limit = o.speed_fraction * body.standing_height;  // per second
  const double slide_limit = o.max_slide * body.standing_height;
  const std::int64_t window = frames_of(o.floor_window);

  // Contacts of one joint: low above its floor and slow, its speed taken over +-1/15 s (2 frames
  // at 30 fps), so that a planted foot that jitters in place counts as planted and one that
  // rolls off does not.
  const std::int64_t span = std::max(1, frames_of(1.0 / 15));
  const auto contacts_of = [&](int joint) {
    std::vector<double> height(static_cast<std::size_t>(n));
    for (std::int64_t f = 0; f < n; ++f)
      height[static_cast<std::size_t>(f)] =
          body.up_sign * at(f, joint)[static_cast<std::size_t>(up)];
    std::vector<bool> low(static_cast<std::size_t>(n)), slow(static_cast<std::size_t>(n));
    for (std::int64_t f = 0; f < n; ++f) {
      const std::int64_t lo = std::max<std::int64_t>(0, f - window),
                         hi = std::min(n - 1, f + window);
      const double floor = *std::min_element(height.begin() + lo, height.begin() + hi + 1);
      const std::int64_t a = std::max<std::int64_t>(0, f - span), b = std::min(n - 1, f + span);
      const Vec3 d = sub(at(b, joint), at(a, joint));
      const double speed =
          std::hypot(d[static_cast<std::size_t>(h1)], d[static_cast<std::size_t>(h2)]) /
          (static_cast<double>(b - a) * motion.frame_time);
      // Planted below the height limit and the speed limit; held until the joint rises above
      // twice the height or moves at four times the speed (a toe swinging through just above
      // the floor), so that the correction fades out while the foot is off the ground.
      const double above = height[static_cast<std::size_t>(f)] - floor;
      low[static_cast<std::size_t>(f)] = above < 2 * height_limit && speed < 4 * speed_limit;
      slow[static_cast<std::size_t>(f)] = above < height_limit && speed < speed_limit;
    }
    std::vector<FootContact> runs = contact_runs(low, slow, min_contact_frames, joint);
    std::vector<double> c;
    for (auto& r : runs) {
      for (std::size_t k = 0; k < 3; ++k) {
        c.clear();
        for (std::int64_t f = r.begin; f < r.end; ++f) {
          if (slow[static_cast<std::size_t>(f)]) c.push_back(at(f, joint)[k]);
        }
        std::nth_element(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(c.size() / 2), c.end());
        r.pin[k] = c[c.size() / 2];
      }
      // It starts where the joint first slows down (a heel sweeping in low is not yet planted)
      // and lasts until it rises or speeds off; at either end, frames further than max_slide
      // from the pin are not held.
      while (!slow[static_cast<std::size_t>(r.begin)]) ++r.begin;
      const auto away = [&](std::int64_t f) {
        const Vec3 d = sub(at(f, joint), r.pin);
        return std::hypot(d[static_cast<std::size_t>(h1)], d[static_cast<std::size_t>(h2)]) >
               slide_limit;
      };
      while (r.end - r.begin > 1 && away(r.begin)) ++r.begin;
      while (r.end - r.begin > 1 && away(r.end - 1)) --r.end;
    }
    return runs;
  };
  const int blend = frames_of(o.blend);
  // A field of displacements known on some frames: across short gaps interpolated, across long
  // ones faded out and in over `blend` frames.
  const auto fill = [&](std::vector<Vec3>& d, const std::vector<bool>& known) {
    for (std::int64_t f = 0; f < n;) {
      if (known[static_cast<std::size_t>(f)]) {
        ++f;
        continue;
      }
      std::int64_t e = f;
      while (e < n && !known[static_cast<std::size_t>(e)]) ++e;
      const bool has_prev = f > 0, has_next = e < n;
      const Vec3 prev = has_prev ? d[static_cast<std::size_t>(f - 1)] : Vec3{0, 0, 0};
      const Vec3 next = has_next ? d[static_cast<std::size_t>(e)] : Vec3{0, 0, 0};
      const std::int64_t gap = e - f;
      for (std::int64_t g = f; g < e; ++g) {
        Vec3 v{0, 0, 0};
        if (has_prev && has_next && gap <= 2 * blend) {
          const double t =
              smoothstep(static_cast<double>(g - f + 1) / static_cast<double>(gap + 1));
          v = add(scale(prev, 1 - t), scale(next, t));
        } else {
          if (has_prev && g - f < blend)
            v = add(v, scale(prev, 1 - smoothstep(static_cast<double>(g - f + 1) / (blend + 1))));
          if (has_next && e - g <= blend)
            v = add(v, scale(next, 1 - smoothstep(static_cast<double>(e - g) / (blend + 1))));
        }
        d[static_cast<std::size_t>(g)] = v;
      }
      f = e;
    }
  };

  // Per leg, per frame, where the ankle, the toe and the tip should be: the ankle moves by
  // move[0] (to its pin while it is planted, else by what puts a planted toe on its pin), and
  // the toe and the tip move by move[1] and move[2] on top of the rigid motion of the foot (to
  // their pins while they are planted).
  struct Plan {
    std::vector<Vec3> move[3];
    std::vector<bool> active;
  };
  std::vector<Plan> plans;
  const double tiny = 1e-9 * body.standing_height;
  for (auto& leg : legs) {
    const int joints[3] = {leg.ankle, leg.toe, leg.tip};
    std::vector<FootContact> runs[3];
    for (int k = 0; k < 3; ++k) {
      if (joints[k] >= 0) runs[k] = contacts_of(joints[k]);
      leg.contacts.insert(leg.contacts.end(), runs[k].begin(), runs[k].end());
    }
    std::sort(leg.contacts.begin(), leg.contacts.end(),
              [](const FootContact& a, const FootContact& b) { return a.begin < b.begin; });
    Plan plan;
    std::vector<bool> known(static_cast<std::size_t>(n), false);
    plan.move[0].assign(static_cast<std::size_t>(n), Vec3{0, 0, 0});
    // While the ankle is planted it goes to its pin; while only the toe is, the ankle moves with
    // the toe's pin. Within `blend` frames of an ankle contact the two mix, so that the heel
    // lifts off (or comes down) smoothly.
    std::vector<int> ankle_run(static_cast<std::size_t>(n), -1);
    std::vector<Vec3> ankle_pin;
    for (const auto& r : runs[0]) {
      ankle_pin.push_back(r.pin);
      for (std::int64_t f = r.begin; f < r.end; ++f) {
        ankle_run[static_cast<std::size_t>(f)] = static_cast<int>(ankle_pin.size()) - 1;
        plan.move[0][static_cast<std::size_t>(f)] = sub(ankle_pin.back(), at(f, leg.ankle));
        known[static_cast<std::size_t>(f)] = true;
      }
    }
    for (const auto& r : runs[1]) {
      const Vec3 pin = r.pin;
      for (std::int64_t f = r.begin; f < r.end; ++f) {
        const auto i = static_cast<std::size_t>(f);
        if (ankle_run[i] >= 0) continue;
        const Vec3 by_toe = sub(pin, at(f, leg.toe));
        // The nearest ankle contact within this toe contact, and how far it is.
        std::int64_t nearest = -1, distance = blend + 1;
        for (std::int64_t g = std::max(r.begin, f - blend); g < std::min(r.end, f + blend + 1);
             ++g) {
          if (ankle_run[static_cast<std::size_t>(g)] >= 0 && std::llabs(g - f) < distance) {
            distance = std::llabs(g - f);
            nearest = g;
          }
        }
        Vec3 move = by_toe;
        if (nearest >= 0) {
          const double t = smoothstep(static_cast<double>(distance) / (blend + 1));
          const Vec3 by_ankle =
              sub(ankle_pin[static_cast<std::size_t>(ankle_run[static_cast<std::size_t>(nearest)])],
                  at(f, leg.ankle));
          move = add(scale(by_ankle, 1 - t), scale(by_toe, t));
        }
        plan.move[0][i] = move;
        known[i] = true;
      }
    }
    fill(plan.move[0], known);
    for (int k = 1; k < 3; ++k) {
      plan.move[k].assign(static_cast<std::size_t>(n), Vec3{0, 0, 0});
      known.assign(static_cast<std::size_t>(n), false);
      for (const auto& r : runs[k]) {
        const Vec3 pin = r.pin;
        for (std::int64_t f = r.begin; f < r.end; ++f) {
          Vec3 carried = plan.move[0][static_cast<std::size_t>(f)];
          if (k == 2) carried = add(carried, plan.move[1][static_cast<std::size_t>(f)]);
          plan.move[k][static_cast<std::size_t>(f)] = sub(sub(pin, at(f, joints[k])), carried);
          known[static_cast<std::size_t>(f)] = true;
        }
      }
      fill(plan.move[k], known);
    }
    plan.active.assign(static_cast<std::size_t>(n), false);
    std::int64_t moved = 0;
    for (std::int64_t f = 0; f < n; ++f) {
      const auto i = static_cast<std::size_t>(f);
      plan.active[i] = norm(plan.move[0][i]) > tiny || norm(plan.move[1][i]) > tiny ||
                       norm(plan.move[2][i]) > tiny;
      leg.largest_correction = std::max(leg.largest_correction, norm(plan.move[0][i]));
      if (plan.active[i]) {
        leg.mean_correction += norm(plan.move[0][i]);
        ++moved;
      }
    }
    if (moved > 0) leg.mean_correction /= static_cast<double>(moved);
    plans.push_back(std::move(plan));
  }

  // Frame by frame: the hip stays where it is, the knee bends in the plane of the hip, the
  // ankle's target and the original knee (two-joint IK), and the ankle and the toe turn so that
  // the toe and the tip reach theirs (else the foot keeps its world orientation).
  Motion out = motion;
  std::vector<bool> changed(static_cast<std::size_t>(n), false);
  std::vector<Mat3> rot;
  std::vector<Vec3> wp;
  std::vector<Vec3> last_pole(legs.size(), Vec3{0, 0, 0});
  const auto write_local = [&](std::int64_t f, std::size_t joint, const Mat3& local) {
    const Joint& j = sk.joints[joint];
    std::vector<int> axes, channel;
    std::vector<double> old;
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      if (!is_rotation(j.channels[c])) continue;
      axes.push_back(channel_axis(j.channels[c]));
      channel.push_back(j.first_channel + static_cast<int>(c));
      old.push_back(motion.value(f, channel.back()));
    }
    std::vector<double> angles = matrix_to_euler(local, axes);
    unwrap_near(angles, old);
    for (std::size_t k = 0; k < angles.size(); ++k) {
      out.values[static_cast<std::size_t>(f * sk.channel_count + channel[k])] = angles[k];
    }
  };
  for (std::int64_t f = 0; f < n; ++f) {
    const auto i = static_cast<std::size_t>(f);
    bool any = false;
    for (const auto& plan : plans) any = any || plan.active[i];
    if (!any) continue;
    world_transforms(sk, local_pose(motion, f), rot, wp);
    for (std::size_t l = 0; l < legs.size(); ++l) {
      if (!plans[l].active[i]) continue;
      CleanedLeg& leg = legs[l];
      const Plan& plan = plans[l];
      const auto hip = static_cast<std::size_t>(leg.hip), knee = static_cast<std::size_t>(leg.knee),
                 ankle = static_cast<std::size_t>(leg.ankle),
                 toe = static_cast<std::size_t>(leg.toe);
      const Vec3 H = wp[hip], K = wp[knee], A = wp[ankle];
      Vec3 T = add(A, plan.move[0][i]);
      const double l1 = norm(sub(K, H)), l2 = norm(sub(A, K));
      const Vec3 v = sub(T, H);
      double dist = norm(v);
      if (dist < 1e-12 || l1 < 1e-12 || l2 < 1e-12) continue;
      const double lo = std::fabs(l1 - l2) + 1e-6 * (l1 + l2), hi = (l1 + l2) * (1 - 1e-6);
      const Vec3 u = scale(v, 1 / dist);
      if (dist < lo || dist > hi) ++leg.unreachable_frames;
      // Soft reach: near full extension the knee moves fast for a small move of the ankle, so a
      // target that stretches the leg beyond 97% of its length (or beyond the clip's own
      // stretch, if more) is approached smoothly and never quite reached.
      const double soft = std::max(norm(sub(A, H)), 0.97 * (l1 + l2));
      if (dist > soft) {
        const double room = hi - soft;
        dist = room > 0 ? soft + room * (1 - std::exp(-(dist - soft) / room)) : std::min(dist, hi);
      }
      dist = std::clamp(dist, lo, hi);
      T = add(H, scale(u, dist));
      // The knee bends the way the clip bends it: the knee's offset from the clip's own hip-ankle
      // line, plus a little of the way the foot points, which decides for a straight leg (and
      // keeps the choice continuous as the leg straightens), then taken square to the new line.
      const Vec3 raw_line = scale(sub(A, H), 1 / std::max(norm(sub(A, H)), 1e-12));
      Vec3 bend = sub(sub(K, H), scale(raw_line, dot(sub(K, H), raw_line)));
      Vec3 foot = sub(wp[toe], A);
      foot = sub(foot, scale(raw_line, dot(foot, raw_line)));
      if (norm(foot) > 1e-12) bend = add(bend, scale(foot, 0.05 * l1 / norm(foot)));
      Vec3 pole = sub(bend, scale(u, dot(bend, u)));
      if (norm(pole) < 1e-9 * l1) pole = last_pole[l];
      if (norm(pole) < 1e-12) continue;  // no bend to go by yet: leave this frame as it is
      pole = scale(pole, 1 / norm(pole));
      last_pole[l] = pole;
      const double a = (l1 * l1 - l2 * l2 + dist * dist) / (2 * dist);
      const double h = std::sqrt(std::max(0.0, l1 * l1 - a * a));
      const Vec3 K2 = add(H, add(scale(u, a), scale(pole, h)));
      const Mat3 r1 = rotation_between(sub(K, H), sub(K2, H));
      const Mat3 r2 = rotation_between(mat_vec(r1, sub(A, K)), sub(T, K2));
      const Mat3 hip_world = mat_mul(r1, rot[hip]);
      const Mat3 knee_world = mat_mul(r2, mat_mul(r1, rot[knee]));
      // The foot: carried rigidly with the ankle, then turned towards the toe's target.
      const Vec3 toe_target = add(add(wp[toe], plan.move[0][i]), plan.move[1][i]);
      const Mat3 turn = rotation_between(sub(wp[toe], A), sub(toe_target, T));
      const Mat3 ankle_world = mat_mul(turn, rot[ankle]);
      const int parent = sk.joints[hip].parent;
      const Mat3 parent_world =
          parent >= 0 ? rot[static_cast<std::size_t>(parent)] : Mat3{1, 0, 0, 0, 1, 0, 0, 0, 1};
      write_local(f, hip, mat_mul(transpose(parent_world), hip_world));
      write_local(f, knee, mat_mul(transpose(hip_world), knee_world));
      write_local(f, ankle, mat_mul(transpose(knee_world), ankle_world));
      if (leg.tip >= 0) {
        const auto tip = static_cast<std::size_t>(leg.tip);
        // Where the foot's turn puts the toe and the tip, then the toe turned towards the tip's
        // target (carried with the foot plus its own move).
        const Vec3 toe_now = add(T, mat_vec(turn, sub(wp[toe], A)));
        const Vec3 tip_carried = add(T, mat_vec(turn, sub(wp[tip], A)));
        const Vec3 tip_target = add(tip_carried, plan.move[2][i]);
        const Mat3 toe_world =
            mat_mul(rotation_between(sub(tip_carried, toe_now), sub(tip_target, toe_now)),
                    mat_mul(turn, rot[toe]));
        write_local(f, toe, mat_mul(transpose(ankle_world), toe_world));
      }
      changed[i] = true;
    }
  }
  if (report) {
    report->legs = legs;
    report->frames_changed = std::count(changed.begin(), changed.end(), true);
  }
  return out;
}

std::string foot_cleanup_json(const Motion& motion, const FootCleanupReport& report) {
  std::string s = "{\"frames_changed\": " + std::to_string(report.frames_changed) + ", \"legs\": [";
  for (std::size_t i = 0; i < report.legs.size(); ++i) {
    const auto& leg = report.legs[i];
    char figures[160];
    std::snprintf(figures, sizeof figures,
                  "\", \"contacts\": %zu, \"mean_correction\": %.6g, \"largest_correction\": %.6g, "
                  "\"unreachable_frames\": %ld}",
                  leg.contacts.size(), leg.mean_correction, leg.largest_correction,
                  long(leg.unreachable_frames));
    s += std::string(i ? ", " : "") + "{\"ankle\": \"" +
         json_escape(motion.skeleton.joints[static_cast<std::size_t>(leg.ankle)].name) + figures;
  }
  return s + "]}";
}

}  // namespace crbm
