// Where a clip's foot skate comes from (docs/quality.md, 2026-12-21): for each BVH file, the
// foot-frames by contact weight w (docs/evaluation.md), with each band's share of the frames, its
// mean horizontal speed and its part of the skate; the plants (runs of frames with the foot below
// h0 / 2), the lowest point of each; and how much a foot near the floor moves up and down from one
// frame to the next. Lengths in the skeleton's unit (cm for Bandai), speeds per second.
//   bench_foot_contacts [--feet NAME,...] FILE.bvh...
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

#include "crbm/motion/bvh.hpp"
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
    double lowest = 0;
    bool in_plant = false;
    for (double x : h) {
      if (x < 0.5 * h0) {
        lowest = in_plant ? std::min(lowest, x) : x;
        in_plant = true;
      } else if (in_plant) {
        plants.push_back(lowest / h0);
        in_plant = false;
      }
    }
  }
  std::printf("%s: skate %.2f, %zu feet, h0 %.2f\n", path.c_str(), m.foot_skate, m.feet.size(), h0);
  for (const Band& b : bands) {
    std::printf("  w in (%.2f, %.2f]: %5.1f%% of foot-frames, speed %6.1f, skate %5.2f\n", b.low,
                b.high, 100 * b.frames / foot_frames, b.frames > 0 ? b.speed / b.frames : 0.0,
                b.skate / foot_frames);
  }
  std::printf("  plants %zu, lowest point %.3f h0 (sd %.3f); near the floor |dh| %.3f h0 a frame\n",
              plants.size(), mean(plants), stddev(plants), mean(near_floor_steps));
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
