// Where a clip's foot skate comes from (docs/quality.md, 2026-12-21): for each BVH file, the
// foot-frames by contact weight w (docs/evaluation.md), with each band's share of the frames, its
// mean horizontal speed and its part of the skate; the plants (runs of frames with the foot below
// h0 / 2), the lowest point of each; and how much a foot near the floor moves up and down from one
// frame to the next. Then how a planted foot (w > 0.9) moves along the direction of travel: its
// mean (a steady slide) and its jitter (what a 5-frame centred mean does not follow), with the
// jitter of the parts that add up to it: the body root's own move, the body root turning with the
// leg held, and the leg's joints. In a real take the parts cancel; a foot whose parts do not
// cancel slides. Last, per foot joint: its part of the skate, its planted speed and share, the
// spread of its plants' lowest points, and the same part and planted speed with each step's own
// floor (the foot's lowest height within half a second either side) in place of the clip's
// lowest level, with the foot's speed over each quarter of those contacts (docs/quality.md,
// 2026-12-25, morning). Lengths in the skeleton's unit (cm for Bandai), speeds per second.
//   bench_foot_contacts [--feet NAME,...] FILE.bvh...
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "crbm/motion/bvh.hpp"
#include "crbm/motion/kinematics.hpp"
#include "crbm/motion_quality.hpp"

namespace {

struct Band {
  double low, high;  // w in (low, high]
  double frames = 0, speed = 0, skate = 0;
};

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

double stddev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return v.empty() ? 0 : std::sqrt(s / static_cast<double>(v.size()));
}

// Each value minus the centred mean of `half` values either side (fewer at the ends).
std::vector<double> jitter(const std::vector<double>& v, int half = 2) {
  std::vector<double> out(v.size());
  const auto n = static_cast<std::ptrdiff_t>(v.size());
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const std::ptrdiff_t a = std::max<std::ptrdiff_t>(0, i - half), b = std::min(n - 1, i + half);
    double s = 0;
    for (std::ptrdiff_t j = a; j <= b; ++j) s += v[static_cast<std::size_t>(j)];
    out[static_cast<std::size_t>(i)] =
        v[static_cast<std::size_t>(i)] - s / static_cast<double>(b - a + 1);
  }
  return out;
}

// The planted feet along the direction of travel (the body root's horizontal move over 15
// frames): per foot-frame f (from f - 1 to f) the foot's move split as root + turn + leg, where
// turn = (R(f) - R(f - 1)) L and L is the foot in the root's frame at f - 1.
void planted_parts(const crbm::Motion& motion, const crbm::MotionMeasures& m, double h0,
                   double planted_weight) {
  using crbm::Mat3;
  using crbm::Vec3;
  const std::int64_t frames = motion.frames;
  const auto root = static_cast<std::size_t>(m.body_root);
  std::vector<Mat3> root_rotation(static_cast<std::size_t>(frames));
  std::vector<std::vector<Vec3>> position(static_cast<std::size_t>(frames));
  std::vector<Mat3> rotation;
  for (std::int64_t f = 0; f < frames; ++f) {
    crbm::world_transforms(motion.skeleton, crbm::local_pose(motion, f), rotation,
                           position[static_cast<std::size_t>(f)]);
    root_rotation[static_cast<std::size_t>(f)] = rotation[root];
  }
  const int up = m.up_axis, a0 = up == 0 ? 1 : 0, a1 = up == 2 ? 1 : 2;
  const double fps = motion.fps();
  // Direction of travel at each move f (from f - 1 to f), over the 15 moves around it.
  std::vector<std::array<double, 2>> direction(static_cast<std::size_t>(frames), {0, 0});
  for (std::int64_t f = 1; f < frames; ++f) {
    const std::int64_t a = std::max<std::int64_t>(0, f - 8), b = std::min(frames - 1, f + 7);
    const Vec3& pa = position[static_cast<std::size_t>(a)][root];
    const Vec3& pb = position[static_cast<std::size_t>(b)][root];
    const double dx = pb[static_cast<std::size_t>(a0)] - pa[static_cast<std::size_t>(a0)],
                 dz = pb[static_cast<std::size_t>(a1)] - pa[static_cast<std::size_t>(a1)];
    const double len = std::hypot(dx, dz);
    if (len > 0) direction[static_cast<std::size_t>(f)] = {dx / len, dz / len};
  }
  const auto forward = [&](const Vec3& d, std::int64_t f) {
    const auto& u = direction[static_cast<std::size_t>(f)];
    return (d[static_cast<std::size_t>(a0)] * u[0] + d[static_cast<std::size_t>(a1)] * u[1]) * fps;
  };
  std::vector<double> mean_move, total_j, root_j, turn_j, leg_j;
  for (std::size_t k = 0; k < m.feet.size(); ++k) {
    const auto foot = static_cast<std::size_t>(m.feet[k]);
    std::vector<double> total(static_cast<std::size_t>(frames), 0.0),
        by_root = total, by_turn = total, by_leg = total;
    for (std::int64_t f = 1; f < frames; ++f) {
      const auto& p0 = position[static_cast<std::size_t>(f - 1)];
      const auto& p1 = position[static_cast<std::size_t>(f)];
      const Mat3& r0 = root_rotation[static_cast<std::size_t>(f - 1)];
      const Mat3& r1 = root_rotation[static_cast<std::size_t>(f)];
      Vec3 foot_move, root_move, relative;
      for (std::size_t i = 0; i < 3; ++i) {
        foot_move[i] = p1[foot][i] - p0[foot][i];
        root_move[i] = p1[root][i] - p0[root][i];
        relative[i] = p0[foot][i] - p0[root][i];
      }
      const Vec3 in_root = crbm::mat_vec(crbm::transpose(r0), relative);
      const Vec3 turned = crbm::mat_vec(r1, in_root);
      Vec3 turn;
      for (std::size_t i = 0; i < 3; ++i) turn[i] = turned[i] - relative[i];
      const auto i = static_cast<std::size_t>(f);
      total[i] = forward(foot_move, f);
      by_root[i] = forward(root_move, f);
      by_turn[i] = forward(turn, f);
      by_leg[i] = total[i] - by_root[i] - by_turn[i];
    }
    const auto jt = jitter(total), jr = jitter(by_root), jn = jitter(by_turn), jl = jitter(by_leg);
    const std::vector<double>& h = m.foot_height[k];
    for (std::int64_t f = 1; f < frames; ++f) {
      const auto i = static_cast<std::size_t>(f);
      if (crbm::contact_weight(h[i], h0) <= planted_weight) continue;
      mean_move.push_back(total[i]);
      total_j.push_back(jt[i]);
      root_j.push_back(jr[i]);
      turn_j.push_back(jn[i]);
      leg_j.push_back(jl[i]);
    }
  }
  const auto rms = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return v.empty() ? 0 : std::sqrt(s / static_cast<double>(v.size()));
  };
  std::printf(
      "  planted, along the travel: mean %+.1f, jitter %.1f; its parts' jitter: root %.1f, root "
      "turning %.1f, leg joints %.1f\n",
      mean(mean_move), rms(total_j), rms(root_j), rms(turn_j), rms(leg_j));
}

// The runs of frames with the foot below h0 / 2 in `h`: the lowest height of each.
std::vector<double> plant_lows(const std::vector<double>& h, double h0) {
  std::vector<double> lows;
  double lowest = 0;
  bool in_plant = false;
  for (double x : h) {
    if (x < 0.5 * h0) {
      lowest = in_plant ? std::min(lowest, x) : x;
      in_plant = true;
    } else if (in_plant) {
      lows.push_back(lowest);
      in_plant = false;
    }
  }
  return lows;
}

// Per foot joint, its part of the skate (the parts add up to the clip's skate) and its planted
// speed, with the clip's floor and with each step's own: the foot's lowest height within `half`
// frames either side. A clip whose plants come down to different levels has few frames near its
// lowest one, so the clip's floor weighs its plants less than a clip that lands at one level.
void per_foot(const crbm::Motion& motion, const crbm::MotionMeasures& m, double h0,
              double planted_weight) {
  const auto half = static_cast<std::ptrdiff_t>(std::lround(0.5 * motion.fps()));
  const double foot_frames =
      static_cast<double>(m.feet.size()) * static_cast<double>(motion.frames - 1);
  double parts = 0;
  for (std::size_t k = 0; k < m.feet.size(); ++k) {
    const std::vector<double>& h = m.foot_height[k];
    const std::vector<double>& v = m.foot_speed[k];  // v[f - 1]: from frame f - 1 to f
    const auto n = static_cast<std::ptrdiff_t>(h.size());
    // w[0]: the contact weight from the clip's floor; w[1]: from each step's own.
    std::vector<double> w[2] = {std::vector<double>(h.size()), std::vector<double>(h.size())};
    for (std::ptrdiff_t f = 0; f < n; ++f) {
      const auto a = h.begin() + std::max<std::ptrdiff_t>(0, f - half);
      const auto b = h.begin() + std::min(n, f + half + 1);
      const auto i = static_cast<std::size_t>(f);
      w[0][i] = crbm::contact_weight(h[i], h0);
      w[1][i] = crbm::contact_weight(h[i] - *std::min_element(a, b), h0);
    }
    double part[2] = {0, 0}, planted[2] = {0, 0}, count[2] = {0, 0};
    for (std::size_t f = 1; f < h.size(); ++f) {
      for (int i = 0; i < 2; ++i) {
        part[i] += v[f - 1] * w[i][f];
        if (w[i][f] > planted_weight) {
          planted[i] += v[f - 1];
          ++count[i];
        }
      }
    }
    // The contacts with each step's own floor (w > 0.5 for 4 frames or more, begun and ended
    // inside the clip): the foot's mean speed over each quarter of them, and their mean length.
    const std::vector<double>& own = w[1];
    double quarter[4] = {0, 0, 0, 0}, in_quarter[4] = {0, 0, 0, 0}, contacts = 0, length = 0;
    for (std::size_t f = 1; f < h.size();) {
      if (own[f] <= 0.5) {
        ++f;
        continue;
      }
      std::size_t end = f;
      while (end < h.size() && own[end] > 0.5) ++end;
      const std::size_t len = end - f;
      if (len >= 4 && own[f - 1] <= 0.5 && end < h.size()) {
        for (std::size_t q = 0, at = f; q < 4; ++q) {  // the first len % 4 quarters one longer
          const std::size_t size = len / 4 + (q < len % 4 ? 1 : 0);
          for (std::size_t i = 0; i < size; ++i, ++at) quarter[q] += v[at - 1];
          in_quarter[q] += static_cast<double>(size);
        }
        ++contacts;
        length += static_cast<double>(len);
      }
      f = end;
    }
    parts += part[0] / foot_frames;
    std::vector<double> lows = plant_lows(h, h0);
    for (double& x : lows) x /= h0;
    const double frames = static_cast<double>(h.size() - 1);
    const auto q = [&](int i) { return in_quarter[i] > 0 ? quarter[i] / in_quarter[i] : 0.0; };
    std::printf(
        "  %s: part %.2f, planted %.1f (%.0f%%), plants' lowest %.3f h0 (sd %.3f); with each "
        "step's own floor: part %.2f, planted %.1f (%.0f%%), %.0f contacts of %.1f frames, speed "
        "by quarter %.1f / %.1f / %.1f / %.1f\n",
        motion.skeleton.joints[static_cast<std::size_t>(m.feet[k])].name.c_str(),
        part[0] / foot_frames, count[0] > 0 ? planted[0] / count[0] : 0.0, 100 * count[0] / frames,
        mean(lows), stddev(lows), part[1] / foot_frames, count[1] > 0 ? planted[1] / count[1] : 0.0,
        100 * count[1] / frames, contacts, contacts > 0 ? length / contacts : 0.0, q(0), q(1), q(2),
        q(3));
  }
  // The parts are the skate's own sum, split by foot: a mismatch is a bug here, not a figure.
  if (std::fabs(parts - m.foot_skate) > 1e-9 * std::max(1.0, m.foot_skate)) {
    throw std::runtime_error("the feet's parts add up to " + std::to_string(parts) +
                             ", not to the clip's skate " + std::to_string(m.foot_skate));
  }
}

void report(const std::string& path, const crbm::MotionQualityOptions& options) {
  const crbm::Motion motion = crbm::read_bvh(path);
  const crbm::MotionMeasures m = crbm::measure_motion(motion, options);
  if (!m.finite) {
    std::printf("%s: not finite\n", path.c_str());
    return;
  }
  const double h0 = options.contact_fraction * m.standing_height;
  std::vector<Band> bands = {{0, 0.25}, {0.25, 0.5}, {0.5, 0.75}, {0.75, 0.9}, {0.9, 1}};
  std::vector<double> plants, near_floor_steps;
  double foot_frames = 0;
  for (std::size_t k = 0; k < m.feet.size(); ++k) {
    const std::vector<double>& h = m.foot_height[k];
    const std::vector<double>& v = m.foot_speed[k];  // v[f - 1]: from frame f - 1 to f
    for (std::size_t f = 1; f < h.size(); ++f) {
      ++foot_frames;
      const double w = crbm::contact_weight(h[f], h0);
      for (Band& b : bands) {
        if (w > b.low && w <= b.high) {
          ++b.frames;
          b.speed += v[f - 1];
          b.skate += v[f - 1] * w;
        }
      }
      if (h[f] < 0.5 * h0 && h[f - 1] < 0.5 * h0)
        near_floor_steps.push_back(std::fabs(h[f] - h[f - 1]) / h0);
    }
    for (double x : plant_lows(h, h0)) plants.push_back(x / h0);
  }
  std::printf("%s: skate %.2f, %zu feet, h0 %.2f\n", path.c_str(), m.foot_skate, m.feet.size(), h0);
  for (const Band& b : bands) {
    std::printf("  w in (%.2f, %.2f]: %5.1f%% of foot-frames, speed %6.1f, skate %5.2f\n", b.low,
                b.high, 100 * b.frames / foot_frames, b.frames > 0 ? b.speed / b.frames : 0.0,
                b.skate / foot_frames);
  }
  std::printf("  plants %zu, lowest point %.3f h0 (sd %.3f); near the floor |dh| %.3f h0 a frame\n",
              plants.size(), mean(plants), stddev(plants), mean(near_floor_steps));
  planted_parts(motion, m, h0, options.planted_weight);
  per_foot(motion, m, h0, options.planted_weight);
}

}  // namespace

int main(int argc, char** argv) {
  crbm::MotionQualityOptions options;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--feet" && i + 1 < argc) {
      std::stringstream names(argv[++i]);
      for (std::string n; std::getline(names, n, ',');) options.feet.push_back(n);
    } else {
      files.push_back(a);
    }
  }
  if (files.empty()) {
    std::fprintf(stderr, "usage: bench_foot_contacts [--feet NAME,...] FILE.bvh...\n");
    return 2;
  }
  try {
    for (const auto& f : files) report(f, options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_foot_contacts: %s\n", e.what());
    return 1;
  }
  return 0;
}
