// Motion-quality measures on clips (docs/evaluation.md defines them).
#include "crbm/motion_quality.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>

#include "crbm/error.hpp"
#include "crbm/motion/features.hpp"
#include "crbm/motion/kinematics.hpp"
#include "crbm/text.hpp"

namespace crbm {
namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// MotionMeasures::level_drift from the lowest foot joint's height at each frame: its lowest point
// per second (shorter clips: per quarter of their frames), the last quarter of those minus the
// first, over h0.
double level_drift(const std::vector<double>& ground, double frame_time, double h0) {
  if (!(h0 > 0)) return 0;
  const auto frames = static_cast<std::int64_t>(ground.size());
  const std::int64_t second = std::max<std::int64_t>(1, std::lround(1.0 / frame_time));
  const std::int64_t window = std::max<std::int64_t>(1, std::min(second, frames / 4));
  std::vector<double> lows;
  for (std::int64_t start = 0; start + window <= frames; start += window)
    lows.push_back(*std::min_element(ground.begin() + start, ground.begin() + start + window));
  const std::size_t quarter = std::max<std::size_t>(1, lows.size() / 4);
  double first = 0, last = 0;
  for (std::size_t k = 0; k < quarter; ++k) {
    first += lows[k];
    last += lows[lows.size() - quarter + k];
  }
  return (last - first) / static_cast<double>(quarter) / h0;
}

}  // namespace

std::vector<int> foot_joints(const Skeleton& skeleton, const std::vector<std::string>& names) {
  std::vector<int> out;
  if (!names.empty()) {
    for (const auto& n : names) {
      const int j = skeleton.find(n);
      if (j < 0) throw InvalidArgument("--feet: '" + n + "' is not a joint of the skeleton");
      out.push_back(j);
    }
    return out;
  }
  for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
    const std::string n = lower(skeleton.joints[j].name);
    if (n.find("foot") != std::string::npos || n.find("toe") != std::string::npos ||
        n.find("ankle") != std::string::npos) {
      out.push_back(static_cast<int>(j));
    }
  }
  if (out.empty()) {
    throw InvalidArgument(
        "no joint is named like a foot (Foot, Toe, Ankle): give --feet NAME,... from: " +
        join_list(skeleton.joints, ", ", [](const auto& j) { return j.name; }));
  }
  return out;
}

double contact_weight(double height, double h0) {
  return h0 > 0 ? std::clamp(2.0 - std::pow(2.0, height / h0), 0.0, 1.0) : 0.0;
}

MotionMeasures measure_motion(const Motion& motion, const MotionQualityOptions& options) {
  if (motion.frames < 4)
    throw InvalidArgument("a clip to measure needs at least 4 frames, got " +
                          std::to_string(motion.frames));
  MotionMeasures m;
  m.frames = motion.frames;
  m.seconds = static_cast<double>(motion.frames) * motion.frame_time;
  for (double v : motion.values) {
    if (!std::isfinite(v)) {
      m.finite = false;
      return m;
    }
  }
  const std::size_t nj = motion.skeleton.joints.size();
  const std::vector<double> pos = world_positions(motion);
  const auto at = [&](std::int64_t f, std::size_t j, int k) {
    return pos[(static_cast<std::size_t>(f) * nj + j) * 3 + static_cast<std::size_t>(k)];
  };
  if (options.body_root >= static_cast<int>(nj)) {
    throw InvalidArgument("the body root's joint index is " + std::to_string(options.body_root) +
                          ", but the skeleton has " + std::to_string(nj) + " joints");
  }
  m.body_root =
      options.body_root >= 0 ? options.body_root : FeaturePipeline::choose_body_root(motion);
  m.feet = foot_joints(motion.skeleton, options.feet);
  const auto root = static_cast<std::size_t>(m.body_root);
  const BodyFrame frame = body_frame(motion, pos, m.body_root, m.feet);
  m.body = frame.body;
  const std::vector<bool>& in_body = m.body;
  m.up_axis = frame.up_axis;
  m.up_sign = frame.up_sign;
  m.standing_height = frame.standing_height;
  const int h1 = (m.up_axis + 1) % 3, h2 = (m.up_axis + 2) % 3;
  const double dt = motion.frame_time;
  const auto horizontal = [&](std::int64_t f, std::size_t j) {
    return std::hypot(at(f, j, h1) - at(f - 1, j, h1), at(f, j, h2) - at(f - 1, j, h2));
  };
  // The root, and the joints relative to it.
  double root_total = 0, joint_total = 0;
  for (std::int64_t f = 1; f < motion.frames; ++f) {
    const double rs = horizontal(f, root) / dt;
    double js = 0;
    int count = 0;
    for (std::size_t j = 0; j < nj; ++j) {
      if (j == root || !in_body[j]) continue;
      double d2 = 0;
      for (int k = 0; k < 3; ++k) {
        const double d = (at(f, j, k) - at(f, root, k)) - (at(f - 1, j, k) - at(f - 1, root, k));
        d2 += d * d;
      }
      js += std::sqrt(d2) / dt;
      ++count;
    }
    js /= std::max(1, count);
    m.root_speed_series.push_back(rs);
    m.joint_speed_series.push_back(js);
    root_total += rs;
    joint_total += js;
  }
  m.root_speed = root_total / static_cast<double>(motion.frames - 1);
  m.joint_speed = joint_total / static_cast<double>(motion.frames - 1);
  // Feet: height above the foot's own lowest level, contact weight, horizontal speed.
  m.contact_height = options.contact_fraction * m.standing_height;
  const double h0 = m.contact_height;
  double skate = 0, planted_speed = 0, planted_frames = 0;
  std::vector<int> contacts;
  std::vector<double> ranges;
  // Per frame, the lowest foot joint's height (for the level drift).
  std::vector<double> ground(static_cast<std::size_t>(motion.frames),
                             std::numeric_limits<double>::infinity());
  for (int foot : m.feet) {
    const auto j = static_cast<std::size_t>(foot);
    std::vector<double> height(static_cast<std::size_t>(motion.frames)), speed;
    double lowest = 1e300;
    for (std::int64_t f = 0; f < motion.frames; ++f) {
      const auto i = static_cast<std::size_t>(f);
      height[i] = m.up_sign * at(f, j, m.up_axis);
      lowest = std::min(lowest, height[i]);
      ground[i] = std::min(ground[i], height[i]);
    }
    for (auto& h : height) h -= lowest;
    const auto weight = [&](double h) { return contact_weight(h, h0); };
    bool on_ground = weight(height[0]) >= 0.5;  // a contact under way at the start is not a new one
    int onsets = 0;
    for (std::int64_t f = 1; f < motion.frames; ++f) {
      const double v = horizontal(f, j) / dt;
      const double h = height[static_cast<std::size_t>(f)];
      const double w = weight(h);
      skate += v * w;
      if (w > options.planted_weight) {
        planted_speed += v;
        ++planted_frames;
      }
      speed.push_back(v);
      // A contact starts when w reaches 0.5 and ends only when the foot is off the ground
      // (w = 0, h >= h0): noise around one level does not count as steps.
      if (!on_ground && w >= 0.5) {
        on_ground = true;
        ++onsets;
      } else if (on_ground && w <= 0.0) {
        on_ground = false;
      }
    }
    contacts.push_back(onsets);
    ranges.push_back(*std::max_element(height.begin(), height.end()));
    m.foot_height.push_back(std::move(height));
    m.foot_speed.push_back(std::move(speed));
  }
  const double foot_frames =
      static_cast<double>(m.feet.size()) * static_cast<double>(motion.frames - 1);
  m.foot_skate = skate / foot_frames;
  m.planted_speed = planted_frames > 0 ? planted_speed / planted_frames : 0;
  m.planted_fraction = planted_frames / foot_frames;
  // Strides: the contacts of the feet that lift (height range at least half the largest foot's;
  // a toe that dips twice in a step does not count double).
  const double lift = *std::max_element(ranges.begin(), ranges.end());
  double onsets = 0;
  int lifting = 0;
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    if (ranges[k] < 0.5 * lift) continue;
    onsets += contacts[k];
    ++lifting;
  }
  m.stride_frequency = onsets / std::max(1, lifting) / m.seconds;
  m.level_drift = level_drift(ground, motion.frame_time, h0);
  // Joint steps relative to the root, over the body's joints.
  for (std::int64_t f = 1; f < motion.frames; ++f) {
    double largest = 0;
    for (std::size_t j = 0; j < nj; ++j) {
      if (!in_body[j]) continue;
      double d2 = 0;
      for (int k = 0; k < 3; ++k) {
        const double d = (at(f, j, k) - at(f, root, k)) - (at(f - 1, j, k) - at(f - 1, root, k));
        d2 += d * d;
      }
      largest = std::max(largest, std::sqrt(d2));
    }
    m.max_joint_step = std::max(m.max_joint_step, largest);
    m.mean_joint_step += largest / static_cast<double>(motion.frames - 1);
  }
  // Jerk: the third difference of root-relative positions over dt^3.
  double jerk = 0;
  std::int64_t terms = 0;
  for (std::int64_t f = 3; f < motion.frames; ++f) {
    for (std::size_t j = 0; j < nj; ++j) {
      if (j == root || !in_body[j]) continue;
      double d2 = 0;
      for (int k = 0; k < 3; ++k) {
        const auto rel = [&](std::int64_t g) { return at(g, j, k) - at(g, root, k); };
        const double d = rel(f) - 3 * rel(f - 1) + 3 * rel(f - 2) - rel(f - 3);
        d2 += d * d;
      }
      jerk += std::sqrt(d2) / (dt * dt * dt);
      ++terms;
    }
  }
  m.jerk = terms ? jerk / static_cast<double>(terms) : 0;
  return m;
}

double longest_freeze(const MotionMeasures& clip, const MotionMeasures& reference,
                      double fraction) {
  if (!clip.finite) return clip.seconds;
  const double root_limit = fraction * reference.root_speed,
               joint_limit = fraction * reference.joint_speed;
  std::int64_t run = 0, longest = 0;
  for (std::size_t f = 0; f < clip.root_speed_series.size(); ++f) {
    const bool frozen =
        clip.root_speed_series[f] < root_limit && clip.joint_speed_series[f] < joint_limit;
    run = frozen ? run + 1 : 0;
    longest = std::max(longest, run);
  }
  return static_cast<double>(longest) * clip.seconds /
         static_cast<double>(std::max<std::int64_t>(1, clip.frames));
}

std::vector<std::vector<double>> style_windows(const Motion& motion, const MotionMeasures& m,
                                               std::int64_t window) {
  if (!m.finite) return {};
  if (window < 4) throw InvalidArgument("style windows need at least 4 frames");
  const std::size_t nj = motion.skeleton.joints.size();
  const std::vector<double> pos = world_positions(motion);
  const auto at = [&](std::int64_t f, std::size_t j, int k) {
    return pos[(static_cast<std::size_t>(f) * nj + j) * 3 + static_cast<std::size_t>(k)];
  };
  const auto root = static_cast<std::size_t>(m.body_root);
  const int h1 = (m.up_axis + 1) % 3, h2 = (m.up_axis + 2) % 3;
  const double scale = m.standing_height > 0 ? m.standing_height : 1.0;
  double lowest = 1e300;
  for (std::int64_t f = 0; f < motion.frames; ++f)
    for (std::size_t j = 0; j < nj; ++j) {
      if (m.body[j]) lowest = std::min(lowest, m.up_sign * at(f, j, m.up_axis));
    }
  std::vector<std::vector<double>> out;
  const std::int64_t w = std::min(window, motion.frames);
  for (std::int64_t start = 0; start + w <= motion.frames;
       start += std::max<std::int64_t>(1, w / 2)) {
    std::vector<double> row;
    for (std::size_t j = 0; j < nj; ++j) {
      if (j == root || !m.body[j]) continue;
      double hs = 0, hss = 0, ds = 0, dss = 0;
      for (std::int64_t f = start; f < start + w; ++f) {
        const double h = (m.up_sign * at(f, j, m.up_axis) - lowest) / scale;
        const double d =
            std::hypot(at(f, j, h1) - at(f, root, h1), at(f, j, h2) - at(f, root, h2)) / scale;
        hs += h;
        hss += h * h;
        ds += d;
        dss += d * d;
      }
      const double n = static_cast<double>(w);
      row.push_back(hs / n);
      row.push_back(std::sqrt(std::max(0.0, hss / n - (hs / n) * (hs / n))));
      row.push_back(ds / n);
      row.push_back(std::sqrt(std::max(0.0, dss / n - (ds / n) * (ds / n))));
    }
    double rs = 0, js = 0;
    for (std::int64_t f = std::max<std::int64_t>(start, 1); f < start + w; ++f) {
      rs += m.root_speed_series[static_cast<std::size_t>(f - 1)];
      js += m.joint_speed_series[static_cast<std::size_t>(f - 1)];
    }
    row.push_back(rs / static_cast<double>(w) / scale);
    row.push_back(js / static_cast<double>(w) / scale);
    out.push_back(std::move(row));
  }
  return out;
}

StyleClassifier::StyleClassifier(const std::vector<std::vector<std::vector<double>>>& clips,
                                 const std::vector<int>& style, int styles, double ridge)
    : styles_(styles) {
  if (clips.size() != style.size() || clips.empty() || styles < 2) {
    throw InvalidArgument(
        "StyleClassifier: needs clips of at least two styles, one style per clip");
  }
  std::int64_t rows = 0;
  std::size_t dim = 0;
  for (const auto& c : clips) {
    rows += static_cast<std::int64_t>(c.size());
    for (const auto& r : c) {
      if (dim == 0) dim = r.size();
      if (r.size() != dim)
        throw InvalidArgument("StyleClassifier: windows of different sizes (another skeleton?)");
    }
  }
  if (rows == 0 || dim == 0) throw InvalidArgument("StyleClassifier: no windows to fit on");
  mean_.assign(dim, 0.0);
  scale_.assign(dim, 0.0);
  for (const auto& c : clips)
    for (const auto& r : c)
      for (std::size_t i = 0; i < dim; ++i) mean_[i] += r[i] / static_cast<double>(rows);
  for (const auto& c : clips)
    for (const auto& r : c)
      for (std::size_t i = 0; i < dim; ++i)
        scale_[i] += (r[i] - mean_[i]) * (r[i] - mean_[i]) / static_cast<double>(rows);
  for (auto& s : scale_) s = s > 1e-12 ? 1.0 / std::sqrt(s) : 0.0;
  const auto n = static_cast<Eigen::Index>(dim + 1);
  Eigen::MatrixXd x(rows, n), y = Eigen::MatrixXd::Zero(rows, styles);
  Eigen::Index r = 0;
  for (std::size_t c = 0; c < clips.size(); ++c) {
    if (style[c] < 0 || style[c] >= styles)
      throw InvalidArgument("StyleClassifier: style index out of range");
    for (const auto& row : clips[c]) {
      for (std::size_t i = 0; i < dim; ++i)
        x(r, static_cast<Eigen::Index>(i)) = (row[i] - mean_[i]) * scale_[i];
      x(r, n - 1) = 1.0;
      y(r, style[c]) = 1.0;
      ++r;
    }
  }
  Eigen::MatrixXd a = x.transpose() * x;
  a.diagonal().head(n - 1).array() += ridge;
  const Eigen::MatrixXd w = a.ldlt().solve(x.transpose() * y);
  weights_.assign(w.data(), w.data() + w.size());  // column-major (features + 1) x styles
}

int StyleClassifier::classify(const std::vector<std::vector<double>>& windows) const {
  if (windows.empty()) return -1;
  const std::size_t dim = mean_.size();
  std::vector<double> score(static_cast<std::size_t>(styles_), 0.0);
  for (const auto& row : windows) {
    if (row.size() != dim)
      throw InvalidArgument("StyleClassifier: a window of another size (another skeleton?)");
    for (int s = 0; s < styles_; ++s) {
      const double* w = weights_.data() + static_cast<std::size_t>(s) * (dim + 1);
      double v = w[dim];
      for (std::size_t i = 0; i < dim; ++i) v += (row[i] - mean_[i]) * scale_[i] * w[i];
      score[static_cast<std::size_t>(s)] += v;
    }
  }
  return static_cast<int>(std::max_element(score.begin(), score.end()) - score.begin());
}

}  // namespace crbm

namespace crbm {
namespace {

// Windows of about a second.
std::int64_t window_frames(const Motion& m) {
  return std::max<std::int64_t>(4, std::lround(1.0 / m.frame_time));
}

std::vector<double> mean_row(const std::vector<std::vector<double>>& rows) {
  std::vector<double> out;
  for (const auto& r : rows) {
    if (out.empty()) out.assign(r.size(), 0.0);
    for (std::size_t i = 0; i < r.size(); ++i) out[i] += r[i] / static_cast<double>(rows.size());
  }
  return out;
}

// The measures of several clips, added up; mean() divides the sums by their count (the largest
// joint step is the largest, and the level drift the furthest either way, not means).
struct MeasureSums {
  MotionMeasures sum;
  int count = 0;
  void add(const MotionMeasures& m) {
    sum.root_speed += m.root_speed;
    sum.stride_frequency += m.stride_frequency;
    sum.foot_skate += m.foot_skate;
    sum.planted_speed += m.planted_speed;
    sum.planted_fraction += m.planted_fraction;
    sum.joint_speed += m.joint_speed;
    sum.mean_joint_step += m.mean_joint_step;
    sum.jerk += m.jerk;
    sum.max_joint_step = std::max(sum.max_joint_step, m.max_joint_step);
    if (std::fabs(m.level_drift) > std::fabs(sum.level_drift)) sum.level_drift = m.level_drift;
    ++count;
  }
  MotionMeasures mean() const {
    MotionMeasures m = sum;
    const double n = std::max(1, count);
    for (double* v : {&m.root_speed, &m.stride_frequency, &m.foot_skate, &m.planted_speed,
                      &m.planted_fraction, &m.joint_speed, &m.mean_joint_step, &m.jerk})
      *v /= n;
    return m;
  }
};

// Where x lies on the way from a to b (the projection onto the segment's line: 0 at a, 1 at b).
double position_between(const std::vector<double>& a, const std::vector<double>& b,
                        const std::vector<double>& x) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < a.size() && i < b.size() && i < x.size(); ++i) {
    num += (x[i] - a[i]) * (b[i] - a[i]);
    den += (b[i] - a[i]) * (b[i] - a[i]);
  }
  return den > 0 ? num / den : 0.5;
}

// Where speed x lies on the way from a to b (0.5 when a and b are the same).
double speed_between(double a, double b, double x) {
  return std::fabs(b - a) > 1e-12 ? (x - a) / (b - a) : 0.5;
}

}  // namespace

int reference_body_root(const std::vector<LabelledClip>& reference) {
  std::map<int, int> votes;
  for (const auto& c : reference) ++votes[FeaturePipeline::choose_body_root(c.motion)];
  int root = -1, best = 0;
  for (const auto& [joint, count] : votes) {
    if (count > best) {
      best = count;
      root = joint;
    }
  }
  return root;
}

QualityReport evaluate_motion(const std::vector<LabelledClip>& generated,
                              const std::vector<LabelledClip>& reference,
                              const MotionQualityOptions& given_options,
                              const std::vector<LabelledClip>& classifier_takes) {
  QualityReport report;
  for (const auto& c : reference) {
    if (std::find(report.reference_styles.begin(), report.reference_styles.end(), c.style) ==
        report.reference_styles.end()) {
      report.reference_styles.push_back(c.style);
    }
  }
  const auto& names = report.reference_styles;
  if (names.size() < 2)
    throw InvalidArgument("the reference needs takes of at least two styles (labelled)");
  const auto index_of = [&](const std::string& style, const std::string& clip) {
    const auto it = std::find(names.begin(), names.end(), style);
    if (it == names.end()) {
      throw InvalidArgument(clip + ": style '" + style +
                            "' is not one of the reference's: " + join_list(names));
    }
    return static_cast<int>(it - names.begin());
  };
  const int joints = reference.front().motion.skeleton.joint_count();
  // One figure for every clip, unless the caller fixed one.
  MotionQualityOptions options = given_options;
  if (options.body_root < 0) options.body_root = reference_body_root(reference);
  report.body_root = options.body_root;
  const auto same_skeleton = [&](const LabelledClip& c) {
    if (c.motion.skeleton.joint_count() != joints ||
        c.motion.skeleton.joints.size() != reference.front().motion.skeleton.joints.size()) {
      throw InvalidArgument(c.name + " has another skeleton than the reference's");
    }
  };
  // The reference: measures, windows and per-style means.
  const std::size_t styles = names.size();
  std::vector<MotionMeasures> ref_measures;
  std::vector<std::vector<std::vector<double>>> ref_windows;
  std::vector<int> ref_style;
  std::vector<MeasureSums> reference_sums(styles);
  std::vector<std::vector<std::vector<double>>> style_window_rows(styles);
  for (const auto& c : reference) {
    same_skeleton(c);
    const MotionMeasures m = measure_motion(c.motion, options);
    if (!m.finite) throw InvalidArgument(c.name + " (reference) holds NaN or Inf");
    const int s = index_of(c.style, c.name);
    ref_windows.push_back(style_windows(c.motion, m, window_frames(c.motion)));
    ref_style.push_back(s);
    reference_sums[static_cast<std::size_t>(s)].add(m);
    for (const auto& w : ref_windows.back())
      style_window_rows[static_cast<std::size_t>(s)].push_back(w);
    report.reference_max_joint_step = std::max(report.reference_max_joint_step, m.max_joint_step);
    ref_measures.push_back(m);
  }
  std::vector<MotionMeasures> style_mean(styles);
  for (std::size_t s = 0; s < styles; ++s) style_mean[s] = reference_sums[s].mean();
  std::vector<std::vector<double>> style_pose(styles);
  for (std::size_t s = 0; s < styles; ++s) style_pose[s] = mean_row(style_window_rows[s]);
  // The classifier: fitted on the classifier takes when given, else on the reference; it is
  // then checked on the reference takes.
  std::vector<std::vector<std::vector<double>>> fit_windows = ref_windows;
  std::vector<int> fit_style = ref_style;
  if (!classifier_takes.empty()) {
    fit_windows.clear();
    fit_style.clear();
    for (const auto& c : classifier_takes) {
      same_skeleton(c);
      const MotionMeasures m = measure_motion(c.motion, options);
      if (!m.finite) throw InvalidArgument(c.name + " (classifier take) holds NaN or Inf");
      fit_style.push_back(index_of(c.style, c.name));
      fit_windows.push_back(style_windows(c.motion, m, window_frames(c.motion)));
    }
  }
  for (std::size_t s = 0; s < styles; ++s) {
    if (std::find(fit_style.begin(), fit_style.end(), static_cast<int>(s)) == fit_style.end()) {
      throw InvalidArgument("the classifier takes have no take of style '" + names[s] + "'");
    }
  }
  const StyleClassifier classifier(fit_windows, fit_style, static_cast<int>(styles));
  for (std::size_t i = 0; i < ref_windows.size(); ++i) {
    report.reference_recognised += classifier.classify(ref_windows[i]) == ref_style[i];
    ++report.reference_clips;
  }
  // The generated clips.
  std::vector<StyleQuality> quality(styles);
  std::vector<MeasureSums> generated_sums(styles);
  std::vector<std::vector<std::vector<double>>> generated_window_rows(styles);
  struct BlendMeasure {  // a blend's speed and mean style row, for its own-style positions
    std::size_t blend, a, b;
    double speed;
    std::vector<double> pose;
  };
  std::vector<BlendMeasure> blend_measures;
  for (std::size_t s = 0; s < styles; ++s) {
    StyleQuality& q = quality[s];
    q.style = names[s];
    q.reference_root_speed = style_mean[s].root_speed;
    q.reference_stride_frequency = style_mean[s].stride_frequency;
    q.reference_foot_skate = style_mean[s].foot_skate;
    q.reference_planted_speed = style_mean[s].planted_speed;
    q.reference_planted_fraction = style_mean[s].planted_fraction;
    q.reference_max_joint_step = style_mean[s].max_joint_step;
    q.reference_jerk = style_mean[s].jerk;
    q.reference_level_drift = style_mean[s].level_drift;
  }
  for (const auto& c : generated) {
    same_skeleton(c);
    const MotionMeasures m = measure_motion(c.motion, options);
    const auto plus = c.style.find('+'), arrow = c.style.find('>');
    if (plus != std::string::npos || arrow != std::string::npos) {
      const auto cut = plus != std::string::npos ? plus : arrow;
      const std::string a = c.style.substr(0, cut), b = c.style.substr(cut + 1);
      const auto ia = static_cast<std::size_t>(index_of(a, c.name)),
                 ib = static_cast<std::size_t>(index_of(b, c.name));
      const MotionMeasures& reference_a = style_mean[ia];
      if (plus != std::string::npos) {
        BlendQuality q{c.name, a, b};
        if (m.finite) {
          const std::vector<double> pose =
              mean_row(style_windows(c.motion, m, window_frames(c.motion)));
          q.speed_position =
              speed_between(style_mean[ia].root_speed, style_mean[ib].root_speed, m.root_speed);
          q.pose_position = position_between(style_pose[ia], style_pose[ib], pose);
          q.between = q.speed_position >= 0 && q.speed_position <= 1 && q.pose_position >= 0 &&
                      q.pose_position <= 1;
          blend_measures.push_back({report.blends.size(), ia, ib, m.root_speed, pose});
        }
        report.blends.push_back(q);
      } else {
        TransitionQuality q{c.name, a, b};
        q.jump = m.finite && report.reference_max_joint_step > 0
                     ? m.max_joint_step / report.reference_max_joint_step
                     : std::numeric_limits<double>::infinity();
        q.longest_freeze = longest_freeze(m, reference_a);
        report.transitions.push_back(q);
      }
      continue;
    }
    const auto s = static_cast<std::size_t>(index_of(c.style, c.name));
    StyleQuality& q = quality[s];
    ++q.clips;
    ++report.clips;
    q.longest_freeze = std::max(q.longest_freeze, longest_freeze(m, style_mean[s]));
    if (!m.finite) continue;
    ++q.finite;
    ++report.finite;
    generated_sums[s].add(m);
    const auto windows = style_windows(c.motion, m, window_frames(c.motion));
    generated_window_rows[s].insert(generated_window_rows[s].end(), windows.begin(), windows.end());
    const bool hit = classifier.classify(windows) == static_cast<int>(s);
    q.recognised += hit;
    report.recognised += hit;
  }
  // The blends against the model's own styles: the generated clips of a and b.
  for (const BlendMeasure& bm : blend_measures) {
    if (generated_window_rows[bm.a].empty() || generated_window_rows[bm.b].empty()) continue;
    BlendQuality& q = report.blends[bm.blend];
    q.own_styles = true;
    q.own_speed_position = speed_between(generated_sums[bm.a].mean().root_speed,
                                         generated_sums[bm.b].mean().root_speed, bm.speed);
    q.own_pose_position = position_between(mean_row(generated_window_rows[bm.a]),
                                           mean_row(generated_window_rows[bm.b]), bm.pose);
  }
  int measured = 0;
  for (std::size_t s = 0; s < styles; ++s) {
    StyleQuality& q = quality[s];
    if (q.clips == 0) continue;
    const MotionMeasures mean = generated_sums[s].mean();  // over the finite clips
    q.root_speed = mean.root_speed;
    q.stride_frequency = mean.stride_frequency;
    q.foot_skate = mean.foot_skate;
    q.max_joint_step = mean.max_joint_step;
    q.mean_joint_step = mean.mean_joint_step;
    q.jerk = mean.jerk;
    q.speed_error = q.reference_root_speed > 0 ? q.root_speed / q.reference_root_speed - 1 : 0;
    q.skate_ratio = q.reference_foot_skate > 0 ? q.foot_skate / q.reference_foot_skate : 0;
    q.stride_error = q.reference_stride_frequency > 0
                         ? q.stride_frequency / q.reference_stride_frequency - 1
                         : 0;
    q.planted_speed = mean.planted_speed;
    q.planted_fraction = mean.planted_fraction;
    q.level_drift = mean.level_drift;
    q.planted_ratio =
        q.reference_planted_speed > 0 ? q.planted_speed / q.reference_planted_speed : 0;
    report.longest_freeze = std::max(report.longest_freeze, q.longest_freeze);
    if (q.finite > 0) {
      report.mean_abs_speed_error += std::fabs(q.speed_error);
      report.mean_skate_ratio += q.skate_ratio;
      ++measured;
    }
    report.styles.push_back(q);
  }
  if (measured) {
    report.mean_abs_speed_error /= measured;
    report.mean_skate_ratio /= measured;
  }
  return report;
}

void check_targets(const MotionTargets& targets) {
  // Written so that NaN fails too.
  if (!(targets.speed > 0) || !(targets.skate > 0) || !(targets.strides >= 0) ||
      !(targets.level_drift >= 0))
    throw InvalidArgument(
        "targets: speed and skate must be positive, strides and level drift at least 0, got " +
        std::to_string(targets.speed) + ", " + std::to_string(targets.skate) + ", " +
        std::to_string(targets.strides) + ", " + std::to_string(targets.level_drift));
}

TargetsMet targets_met(const QualityReport& report, const MotionTargets& targets) {
  check_targets(targets);
  TargetsMet out;
  for (const StyleQuality& q : report.styles) {
    const bool ok = q.clips > 0 && q.finite == q.clips && q.recognised == q.clips &&
                    std::fabs(q.speed_error) <= targets.speed && q.skate_ratio <= targets.skate &&
                    (targets.strides <= 0 || std::fabs(q.stride_error) <= targets.strides) &&
                    (targets.level_drift <= 0 || std::fabs(q.level_drift) <= targets.level_drift);
    (ok ? out.met : out.missed).push_back(q.style);
  }
  for (const BlendQuality& b : report.blends)
    if (!b.between) out.blends_missed.push_back(b.name);
  // A non-finite clip counts as frozen for its whole length, and is not smooth.
  for (const TransitionQuality& t : report.transitions)
    if (!t.smooth() || t.longest_freeze > 0) out.transitions_missed.push_back(t.name);
  return out;
}

}  // namespace crbm
