// crbm evaluate: generated clips measured against real takes, per style and overall (root speed,
// stride frequency, foot skate, joint steps, jerk, freezing, style recognition, blends and
// transitions; the measures are evaluate_motion's, docs/evaluation.md defines them).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "commands.hpp"
#include "common.hpp"
#include "crbm/error.hpp"
#include "crbm/files.hpp"
#include "crbm/motion/dataset.hpp"
#include "crbm/motion_quality.hpp"

namespace crbm::cli {
namespace fs = std::filesystem;
namespace {

struct EvaluateOptions {
  std::vector<std::string> generated, reference, classifier, given, feet;
  std::string labels_csv, pattern, reference_labels, reference_pattern, html;
  bool json = false;
  MotionTargets targets;
};

// The style a generated file's name says, for files no other source labels: "<style>" (with a
// stream suffix "-2" or "_2" allowed), "blend_<a>_<b>" (a 50/50 blend) or "transition_<a>_<b>"
// (crbm demo's names). Empty when the name says none.
std::string style_from_name(const std::string& stem, const std::vector<std::string>& styles) {
  const auto is_style = [&](const std::string& s) { return std::find(styles.begin(), styles.end(), s) != styles.end(); };
  if (is_style(stem)) return stem;
  for (const auto& s : styles) {
    if (stem.size() > s.size() + 1 && stem.compare(0, s.size(), s) == 0 && (stem[s.size()] == '-' || stem[s.size()] == '_')) {
      const std::string rest = stem.substr(s.size() + 1);
      if (!rest.empty() && std::all_of(rest.begin(), rest.end(), [](unsigned char c) { return std::isdigit(c); })) return s;
    }
  }
  for (const auto& [prefix, joiner] : {std::pair<std::string, std::string>{"blend_", "+"}, {"transition_", ">"}}) {
    if (stem.rfind(prefix, 0) != 0) continue;
    const std::string rest = stem.substr(prefix.size());
    for (const auto& a : styles) {
      if (rest.size() > a.size() + 1 && rest.compare(0, a.size(), a) == 0 && rest[a.size()] == '_' && is_style(rest.substr(a.size() + 1))) {
        return a + joiner + rest.substr(a.size() + 1);
      }
    }
  }
  return "";
}

std::vector<LabelledClip> labelled(const MotionDataset& d) {
  std::vector<LabelledClip> out;
  for (const auto& t : d.takes) out.push_back({t.name, t.style >= 0 ? d.styles[static_cast<std::size_t>(t.style)] : "", t.motion});
  return out;
}

std::string percent(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.0f%%", 100 * v);
  return buf;
}

int run_evaluate(const EvaluateOptions& o) {
  if (o.reference.empty()) throw InvalidArgument("crbm evaluate needs --reference (real takes, labelled with their styles)");
  if (!o.html.empty()) check_output_path(o.html);
  DatasetOptions ro;
  ro.labels_csv = o.reference_labels;
  ro.pattern = o.reference_pattern;
  const MotionDataset reference = load_motion_dataset(o.reference, ro);
  if (reference.styles.size() < 2) {
    throw InvalidArgument("the reference takes need style labels of at least two styles (a labels.csv beside them, "
                          "--reference-labels or --reference-pattern)");
  }
  // The generated clips: --style FILE=STYLE, --labels, --label-pattern, else the file's name.
  DatasetOptions go;
  go.labels_csv = o.labels_csv;
  go.pattern = o.pattern;
  for (const auto& g : o.given) {
    const auto eq = g.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == g.size()) throw InvalidArgument("--style wants FILE=STYLE, got '" + g + "'");
    go.given[fs::path(g.substr(0, eq)).filename().string()] = g.substr(eq + 1);
  }
  if (o.labels_csv.empty() && o.pattern.empty()) {
    for (const auto& file : list_bvh_files(o.generated)) {
      const std::string name = fs::path(file).filename().string();
      if (go.given.count(name)) continue;
      const std::string style = style_from_name(fs::path(file).stem().string(), reference.styles);
      if (style.empty()) {
        throw InvalidArgument("cannot tell the style of " + file + ": name it after a style (or blend_A_B, transition_A_B), "
                              "or give --style " + name + "=STYLE");
      }
      go.given[name] = style;
    }
  }
  const MotionDataset generated = load_motion_dataset(o.generated, go);
  MotionQualityOptions mq;
  mq.feet = o.feet;
  std::vector<LabelledClip> classifier_takes;
  if (!o.classifier.empty()) {
    const MotionDataset fit = load_motion_dataset(o.classifier, ro);
    if (fit.styles.empty()) throw InvalidArgument("the --classifier-data takes need style labels (as --reference's)");
    classifier_takes = labelled(fit);
  }
  const std::vector<LabelledClip> gen_clips = labelled(generated), ref_clips = labelled(reference);
  const QualityReport r = evaluate_motion(gen_clips, ref_clips, mq, classifier_takes);
  const TargetsMet targets = styles_meeting(r, o.targets);
  const auto join = [](const std::vector<std::string>& names, const char* quote) {
    std::string s;
    for (const auto& n : names) s += (s.empty() ? "" : ", ") + std::string(quote) + json_escape(n) + quote;
    return s;
  };
  if (!o.html.empty()) write_file_atomically(o.html, quality_page_html(r, gen_clips, ref_clips, mq));
  if (o.json) {
    std::ostringstream j;
    j.precision(6);
    j << "{\"clips\": " << r.clips << ", \"finite\": " << r.finite << ", \"recognised\": " << r.recognised
      << ", \"reference_recognised\": " << r.reference_recognised << ", \"reference_clips\": " << r.reference_clips
      << ", \"mean_abs_speed_error\": " << r.mean_abs_speed_error << ", \"mean_skate_ratio\": " << r.mean_skate_ratio
      << ", \"longest_freeze\": " << r.longest_freeze << ", \"targets\": {\"speed\": " << o.targets.speed
      << ", \"skate\": " << o.targets.skate << ", \"met\": [" << join(targets.met, "\"") << "], \"missed\": ["
      << join(targets.missed, "\"") << "]}, \"styles\": [";
    for (std::size_t i = 0; i < r.styles.size(); ++i) {
      const StyleQuality& q = r.styles[i];
      j << (i ? ", " : "") << "{\"style\": \"" << json_escape(q.style) << "\", \"clips\": " << q.clips << ", \"finite\": " << q.finite
        << ", \"root_speed\": " << q.root_speed << ", \"reference_root_speed\": " << q.reference_root_speed
        << ", \"speed_error\": " << q.speed_error << ", \"stride_frequency\": " << q.stride_frequency
        << ", \"reference_stride_frequency\": " << q.reference_stride_frequency << ", \"foot_skate\": " << q.foot_skate
        << ", \"reference_foot_skate\": " << q.reference_foot_skate << ", \"skate_ratio\": " << q.skate_ratio
        << ", \"max_joint_step\": " << q.max_joint_step << ", \"reference_max_joint_step\": " << q.reference_max_joint_step
        << ", \"mean_joint_step\": " << q.mean_joint_step << ", \"jerk\": " << q.jerk << ", \"reference_jerk\": " << q.reference_jerk
        << ", \"recognised\": " << q.recognised << ", \"longest_freeze\": " << q.longest_freeze << "}";
    }
    j << "], \"blends\": [";
    for (std::size_t i = 0; i < r.blends.size(); ++i) {
      const BlendQuality& b = r.blends[i];
      j << (i ? ", " : "") << "{\"clip\": \"" << json_escape(b.name) << "\", \"a\": \"" << json_escape(b.a) << "\", \"b\": \""
        << json_escape(b.b) << "\", \"speed_position\": " << b.speed_position << ", \"pose_position\": " << b.pose_position
        << ", \"between\": " << (b.between ? "true" : "false") << "}";
    }
    j << "], \"transitions\": [";
    for (std::size_t i = 0; i < r.transitions.size(); ++i) {
      const TransitionQuality& t = r.transitions[i];
      j << (i ? ", " : "") << "{\"clip\": \"" << json_escape(t.name) << "\", \"a\": \"" << json_escape(t.a) << "\", \"b\": \""
        << json_escape(t.b) << "\", \"jump\": " << t.jump << ", \"longest_freeze\": " << t.longest_freeze << "}";
    }
    j << "]}";
    std::printf("%s\n", j.str().c_str());
    return 0;
  }
  std::printf("%d generated clips against %d reference takes of %zu styles (units: the skeleton's, per second)\n\n",
              r.clips + static_cast<int>(r.blends.size() + r.transitions.size()), r.reference_clips, r.reference_styles.size());
  std::printf("| style | clips | root speed (real) | speed error | strides/s (real) | foot skate (real) | skate ratio | largest step (real) | jerk (real) | recognised | longest freeze |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const StyleQuality& q : r.styles) {
    std::printf("| %s | %d%s | %.1f (%.1f) | %s | %.2f (%.2f) | %.2f (%.2f) | %.2fx | %.2f (%.2f) | %.0f (%.0f) | %d/%d | %.1f s |\n",
                q.style.c_str(), q.clips, q.finite < q.clips ? " (NaN in some)" : "", q.root_speed, q.reference_root_speed,
                percent(q.speed_error).c_str(), q.stride_frequency, q.reference_stride_frequency, q.foot_skate,
                q.reference_foot_skate, q.skate_ratio, q.max_joint_step, q.reference_max_joint_step, q.jerk, q.reference_jerk,
                q.recognised, q.clips, q.longest_freeze);
  }
  std::printf("\noverall: %d/%d clips recognised (the classifier on the reference takes: %d/%d), mean |speed error| %.0f%%, "
              "mean skate ratio %.2fx, longest freeze %.1f s, %d/%d clips finite\n",
              r.recognised, r.clips, r.reference_recognised, r.reference_clips, 100 * r.mean_abs_speed_error, r.mean_skate_ratio,
              r.longest_freeze, r.finite, r.clips);
  if (!r.styles.empty()) {
    std::printf("targets (speed within %.0f%%, skate at most %.2gx, recognised): %zu of %zu styles meet them%s%s\n",
                100 * o.targets.speed, o.targets.skate, targets.met.size(), r.styles.size(),
                targets.missed.empty() ? "" : "; missed: ", join(targets.missed, "").c_str());
  }
  for (const BlendQuality& b : r.blends) {
    std::printf("blend %s (%s + %s): speed at %.2f, pose at %.2f of the way from %s to %s: %s\n", b.name.c_str(), b.a.c_str(),
                b.b.c_str(), b.speed_position, b.pose_position, b.a.c_str(), b.b.c_str(), b.between ? "between" : "not between");
  }
  for (const TransitionQuality& t : r.transitions) {
    std::printf("transition %s (%s -> %s): largest step %.2fx the data's largest (%s), longest freeze %.1f s\n", t.name.c_str(),
                t.a.c_str(), t.b.c_str(), t.jump, t.jump <= 1 ? "smooth" : "a jump", t.longest_freeze);
  }
  return 0;
}

}  // namespace

Runner add_evaluate_command(CLI::App& app) {
  auto o = std::make_shared<EvaluateOptions>();
  auto* cmd = app.add_subcommand("evaluate", "Measure generated BVH clips against real takes, per style: speed, foot skate, steps, style");
  cmd->add_option("generated", o->generated, "Generated BVH files or folders")->required();
  cmd->add_option("--reference", o->reference, "Real BVH takes or folders, labelled with their styles")->required();
  cmd->add_option("--classifier-data", o->classifier,
                  "Real takes to fit the style classifier on (default: --reference), labelled as --reference is");
  cmd->add_option("--reference-labels", o->reference_labels, "labels.csv for the reference (default: one beside the takes)");
  cmd->add_option("--reference-pattern", o->reference_pattern, "Regex whose first group in a reference file name is its style");
  cmd->add_option("--style", o->given, "FILE=STYLE for a generated file (STYLE may be A+B, a blend, or A>B, a transition)");
  cmd->add_option("--labels", o->labels_csv, "labels.csv for the generated files");
  cmd->add_option("--label-pattern", o->pattern, "Regex whose first group in a generated file name is its style");
  cmd->add_option("--feet", o->feet, "Foot joints (default: names with Foot, Toe or Ankle)")->delimiter(',');
  cmd->add_option("--html", o->html, "Page of plots to write: feet height and speed over time, speed and skate per style");
  cmd->add_option("--target-speed", o->targets.speed, "Per-style target: speed within this fraction of the takes' (0.10)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--target-skate", o->targets.skate, "Per-style target: skate at most this times the takes' (1.3)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--json", o->json, "Machine-readable result");
  return [=]() -> int { return *cmd ? run_evaluate(*o) : -1; };
}

}  // namespace crbm::cli
