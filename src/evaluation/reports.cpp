// The evaluation's reports as JSON (what `crbm predict --json` and `crbm evaluate --json` print,
// and what the Python module returns), and loading labelled clips for evaluate_motion from files.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <utility>

#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"
#include "crbm/files.hpp"
#include "crbm/motion/dataset.hpp"
#include "crbm/motion_quality.hpp"

namespace crbm {
namespace fs = std::filesystem;
namespace {

// The style a generated file's name says: "<style>" (with a stream suffix "-2" or "_2"
// allowed), "blend_<a>_<b>" (a 50/50 blend) or "transition_<a>_<b>" (crbm demo's names). Empty
// when the name says none.
std::string style_from_name(const std::string& stem, const std::vector<std::string>& styles) {
  const auto is_style = [&](const std::string& s) {
    return std::find(styles.begin(), styles.end(), s) != styles.end();
  };
  if (is_style(stem)) return stem;
  for (const auto& s : styles) {
    if (stem.size() > s.size() + 1 && stem.compare(0, s.size(), s) == 0 &&
        (stem[s.size()] == '-' || stem[s.size()] == '_')) {
      const std::string rest = stem.substr(s.size() + 1);
      if (!rest.empty() &&
          std::all_of(rest.begin(), rest.end(), [](unsigned char c) { return std::isdigit(c); }))
        return s;
    }
  }
  for (const auto& [prefix, joiner] :
       {std::pair<std::string, std::string>{"blend_", "+"}, {"transition_", ">"}}) {
    if (stem.rfind(prefix, 0) != 0) continue;
    const std::string rest = stem.substr(prefix.size());
    for (const auto& a : styles) {
      if (rest.size() > a.size() + 1 && rest.compare(0, a.size(), a) == 0 &&
          rest[a.size()] == '_' && is_style(rest.substr(a.size() + 1))) {
        return a + joiner + rest.substr(a.size() + 1);
      }
    }
  }
  return "";
}

std::vector<LabelledClip> labelled(const MotionDataset& d) {
  std::vector<LabelledClip> out;
  for (const auto& t : d.takes)
    out.push_back(
        {t.name, t.style >= 0 ? d.styles[static_cast<std::size_t>(t.style)] : "", t.motion});
  return out;
}

std::string quoted_list(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "\"" : ", \"") + json_escape(n) + "\"";
  return s;
}

}  // namespace

std::string prediction_report_json(const PredictionReport& report) {
  std::string s = "{\"frames\": " + std::to_string(report.frames) +
                  ", \"dims\": " + std::to_string(report.dims) + ", \"features\": [";
  for (std::size_t k = 0; k < report.features.size(); ++k)
    s += std::string(k ? ", " : "") + "\"" + json_escape(report.features[k]) + "\"";
  s += "], \"results\": [";
  for (std::size_t i = 0; i < report.rows.size(); ++i) {
    const auto& r = report.rows[i];
    char figures[96];
    std::snprintf(figures, sizeof figures, "\", \"mean_sum_squared\": %.6f, \"rms\": %.6f",
                  r.score.mean_sum_squared, r.score.rms);
    s += std::string(i ? ", " : "") + "{\"predictor\": \"" + json_escape(r.predictor) + figures +
         ", \"rms_per_dim\": [";
    for (std::size_t k = 0; k < r.score.rms_per_dim.size(); ++k) {
      char v[32];
      std::snprintf(v, sizeof v, "%s%.6f", k ? ", " : "", r.score.rms_per_dim[k]);
      s += v;
    }
    s += "]}";
  }
  return s + "]}";
}

std::string quality_report_json(const QualityReport& r, const MotionTargets& targets) {
  const TargetsMet met = targets_met(r, targets);
  std::ostringstream j;
  j.precision(6);
  j << "{\"clips\": " << r.clips << ", \"finite\": " << r.finite
    << ", \"recognised\": " << r.recognised
    << ", \"reference_recognised\": " << r.reference_recognised
    << ", \"reference_clips\": " << r.reference_clips
    << ", \"mean_abs_speed_error\": " << r.mean_abs_speed_error
    << ", \"mean_skate_ratio\": " << r.mean_skate_ratio
    << ", \"longest_freeze\": " << r.longest_freeze
    << ", \"targets\": {\"speed\": " << targets.speed << ", \"skate\": " << targets.skate
    << ", \"strides\": " << targets.strides << ", \"level_drift\": " << targets.level_drift
    << ", \"met\": [" << quoted_list(met.met) << "], \"missed\": [" << quoted_list(met.missed)
    << "], \"blends_missed\": [" << quoted_list(met.blends_missed) << "], \"transitions_missed\": ["
    << quoted_list(met.transitions_missed)
    << "], \"all_met\": " << (met.all_met() ? "true" : "false") << "}, \"styles\": [";
  for (std::size_t i = 0; i < r.styles.size(); ++i) {
    const StyleQuality& q = r.styles[i];
    j << (i ? ", " : "") << "{\"style\": \"" << json_escape(q.style) << "\", \"clips\": " << q.clips
      << ", \"finite\": " << q.finite << ", \"root_speed\": " << q.root_speed
      << ", \"reference_root_speed\": " << q.reference_root_speed
      << ", \"speed_error\": " << q.speed_error << ", \"stride_frequency\": " << q.stride_frequency
      << ", \"reference_stride_frequency\": " << q.reference_stride_frequency
      << ", \"stride_error\": " << q.stride_error << ", \"foot_skate\": " << q.foot_skate
      << ", \"reference_foot_skate\": " << q.reference_foot_skate
      << ", \"skate_ratio\": " << q.skate_ratio << ", \"planted_speed\": " << q.planted_speed
      << ", \"reference_planted_speed\": " << q.reference_planted_speed
      << ", \"planted_ratio\": " << q.planted_ratio
      << ", \"planted_fraction\": " << q.planted_fraction
      << ", \"reference_planted_fraction\": " << q.reference_planted_fraction
      << ", \"level_drift\": " << q.level_drift
      << ", \"reference_level_drift\": " << q.reference_level_drift
      << ", \"max_joint_step\": " << q.max_joint_step
      << ", \"reference_max_joint_step\": " << q.reference_max_joint_step
      << ", \"mean_joint_step\": " << q.mean_joint_step << ", \"jerk\": " << q.jerk
      << ", \"reference_jerk\": " << q.reference_jerk << ", \"recognised\": " << q.recognised
      << ", \"longest_freeze\": " << q.longest_freeze << "}";
  }
  j << "], \"blends\": [";
  for (std::size_t i = 0; i < r.blends.size(); ++i) {
    const BlendQuality& b = r.blends[i];
    j << (i ? ", " : "") << "{\"clip\": \"" << json_escape(b.name) << "\", \"a\": \""
      << json_escape(b.a) << "\", \"b\": \"" << json_escape(b.b)
      << "\", \"speed_position\": " << b.speed_position
      << ", \"pose_position\": " << b.pose_position
      << ", \"between\": " << (b.between ? "true" : "false");
    if (b.own_styles) {
      j << ", \"own_speed_position\": " << b.own_speed_position
        << ", \"own_pose_position\": " << b.own_pose_position;
    }
    j << "}";
  }
  j << "], \"transitions\": [";
  for (std::size_t i = 0; i < r.transitions.size(); ++i) {
    const TransitionQuality& t = r.transitions[i];
    j << (i ? ", " : "") << "{\"clip\": \"" << json_escape(t.name) << "\", \"a\": \""
      << json_escape(t.a) << "\", \"b\": \"" << json_escape(t.b) << "\", \"jump\": " << t.jump
      << ", \"longest_freeze\": " << t.longest_freeze << "}";
  }
  j << "]}";
  return j.str();
}

MotionEvaluation evaluate_motion_files(const MotionFiles& files,
                                       const MotionQualityOptions& options) {
  if (files.reference.empty())
    throw InvalidArgument(
        "evaluation needs reference takes (real takes, labelled with their styles)");
  DatasetOptions ro;
  ro.labels_csv = files.reference_labels;
  ro.pattern = files.reference_pattern;
  const MotionDataset reference = load_motion_dataset(files.reference, ro);
  if (reference.styles.size() < 2) {
    throw InvalidArgument(
        "the reference takes need style labels of at least two styles (a labels.csv beside them, "
        "reference labels or a reference pattern)");
  }
  DatasetOptions go;
  go.labels_csv = files.labels_csv;
  go.pattern = files.pattern;
  go.given = files.given;
  if (files.labels_csv.empty() && files.pattern.empty()) {
    for (const auto& file : list_bvh_files(files.generated)) {
      const std::string name = fs::path(file).filename().string();
      if (go.given.count(name)) continue;
      const std::string style = style_from_name(fs::path(file).stem().string(), reference.styles);
      if (style.empty()) {
        throw InvalidArgument("cannot tell the style of " + file +
                              ": name it after a style (or blend_A_B, transition_A_B), "
                              "or give its style (crbm evaluate --style " +
                              name + "=STYLE)");
      }
      go.given[name] = style;
    }
  }
  const MotionDataset generated = load_motion_dataset(files.generated, go);
  std::vector<LabelledClip> classifier_takes;
  if (!files.classifier.empty()) {
    const MotionDataset fit = load_motion_dataset(files.classifier, ro);
    if (fit.styles.empty())
      throw InvalidArgument("the classifier's takes need style labels (as the reference's)");
    classifier_takes = labelled(fit);
  }
  MotionEvaluation out;
  out.generated = labelled(generated);
  out.reference = labelled(reference);
  out.report = evaluate_motion(out.generated, out.reference, options, classifier_takes);
  return out;
}

}  // namespace crbm
