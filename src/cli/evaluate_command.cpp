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
#include "crbm/text.hpp"

namespace crbm::cli {
namespace fs = std::filesystem;
namespace {

struct EvaluateOptions {
  std::vector<std::string> generated, reference, classifier, given, feet;
  std::string labels_csv, pattern, reference_labels, reference_pattern, html;
  bool json = false;
  MotionTargets targets;
};

std::string percent(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.0f%%", 100 * v);
  return buf;
}

int run_evaluate(const EvaluateOptions& o) {
  // --reference is required by the option parser; evaluate_motion_files checks its labels.
  if (!o.html.empty()) check_output_file(o.html);
  MotionFiles files;
  files.generated = o.generated;
  files.reference = o.reference;
  files.classifier = o.classifier;
  files.given = given_styles(o.given);
  files.labels_csv = o.labels_csv;
  files.pattern = o.pattern;
  files.reference_labels = o.reference_labels;
  files.reference_pattern = o.reference_pattern;
  MotionQualityOptions mq;
  mq.feet = o.feet;
  const MotionEvaluation e = evaluate_motion_files(files, mq);
  const QualityReport& r = e.report;
  const TargetsMet targets = targets_met(r, o.targets);
  if (!o.html.empty())
    write_file_atomically(o.html, quality_page_html(r, e.generated, e.reference, mq));
  if (o.json) {
    std::printf("%s\n", quality_report_json(r, o.targets).c_str());
    return 0;
  }
  std::printf(
      "%d generated clips against %d reference takes of %zu styles (units: the skeleton's, per "
      "second)\n\n",
      r.clips + static_cast<int>(r.blends.size() + r.transitions.size()), r.reference_clips,
      r.reference_styles.size());
  // The per-style table and its totals, when some clip is of one style (not only blends and
  // transitions).
  if (!r.styles.empty()) {
    std::printf(
        "| style | clips | root speed (real) | speed error | strides/s (real) | "
        "foot skate (real) | skate ratio | planted foot speed (real) | ground level drift (real) "
        "| largest step (real) | jerk (real) | recognised | longest freeze |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const StyleQuality& q : r.styles) {
      std::printf(
          "| %s | %d%s | %.1f (%.1f) | %s | %.2f (%.2f) | %.2f (%.2f) | %.2fx | %.1f (%.1f) | "
          "%+.2f (%+.2f) h0 | %.2f (%.2f) | %.0f (%.0f) | %d/%d | %.1f s |\n",
          q.style.c_str(), q.clips, q.finite < q.clips ? " (NaN in some)" : "", q.root_speed,
          q.reference_root_speed, percent(q.speed_error).c_str(), q.stride_frequency,
          q.reference_stride_frequency, q.foot_skate, q.reference_foot_skate, q.skate_ratio,
          q.planted_speed, q.reference_planted_speed, q.level_drift, q.reference_level_drift,
          q.max_joint_step, q.reference_max_joint_step, q.jerk, q.reference_jerk, q.recognised,
          q.clips, q.longest_freeze);
    }
    std::printf(
        "\noverall: %d/%d clips recognised (the classifier on the reference takes: %d/%d), mean "
        "|speed error| %.0f%%, "
        "mean skate ratio %.2fx, longest freeze %.1f s, %d/%d clips finite\n",
        r.recognised, r.clips, r.reference_recognised, r.reference_clips,
        100 * r.mean_abs_speed_error, r.mean_skate_ratio, r.longest_freeze, r.finite, r.clips);
    char strides[48] = "", level[64] = "";
    if (o.targets.strides > 0)
      std::snprintf(strides, sizeof strides, ", strides/s within %.0f%%", 100 * o.targets.strides);
    if (o.targets.level_drift > 0)
      std::snprintf(level, sizeof level, ", ground level within %.2g h0", o.targets.level_drift);
    std::printf(
        "targets (speed within %.0f%%, skate at most %.2gx%s%s, recognised): %zu of %zu styles "
        "meet them%s%s\n",
        100 * o.targets.speed, o.targets.skate, strides, level, targets.met.size(), r.styles.size(),
        targets.missed.empty() ? "" : "; missed: ", join_list(targets.missed).c_str());
  }
  for (const BlendQuality& b : r.blends) {
    std::printf("blend %s (%s + %s): speed at %.2f, pose at %.2f of the way from %s to %s: %s",
                b.name.c_str(), b.a.c_str(), b.b.c_str(), b.speed_position, b.pose_position,
                b.a.c_str(), b.b.c_str(), b.between ? "between" : "not between");
    if (b.own_styles) {
      std::printf("; from the generated %s to %s: speed at %.2f, pose at %.2f", b.a.c_str(),
                  b.b.c_str(), b.own_speed_position, b.own_pose_position);
    }
    std::printf("\n");
  }
  for (const TransitionQuality& t : r.transitions) {
    std::printf(
        "transition %s (%s -> %s): largest step %.2fx the data's largest (%s), longest freeze %.1f "
        "s\n",
        t.name.c_str(), t.a.c_str(), t.b.c_str(), t.jump, t.smooth() ? "smooth" : "a jump",
        t.longest_freeze);
  }
  // With blends or transitions, the verdict over everything measured (docs/evaluation.md).
  if (!r.blends.empty() || !r.transitions.empty()) {
    std::vector<std::string> missed = targets.missed;
    for (const auto* names : {&targets.blends_missed, &targets.transitions_missed})
      missed.insert(missed.end(), names->begin(), names->end());
    std::printf(
        "every target: %s (%zu of %zu styles, %zu of %zu blends between, %zu of %zu transitions "
        "smooth without a freeze)%s%s\n",
        targets.all_met() ? "met" : "missed", targets.met.size(), r.styles.size(),
        r.blends.size() - targets.blends_missed.size(), r.blends.size(),
        r.transitions.size() - targets.transitions_missed.size(), r.transitions.size(),
        missed.empty() ? "" : "; missed: ", join_list(missed).c_str());
  }
  return 0;
}

}  // namespace

Runner add_evaluate_command(CLI::App& app) {
  auto o = std::make_shared<EvaluateOptions>();
  auto* cmd = app.add_subcommand(
      "evaluate",
      "Measure generated BVH clips against real takes, per style: speed, foot skate, steps, style");
  cmd->add_option("generated", o->generated, "Generated BVH files or folders")->required();
  cmd->add_option("--reference", o->reference,
                  "Real BVH takes or folders, labelled with their styles")
      ->required();
  cmd->add_option("--classifier-data", o->classifier,
                  "Real takes to fit the style classifier on (default: --reference), labelled as "
                  "--reference is");
  cmd->add_option("--reference-labels", o->reference_labels,
                  "labels.csv for the reference (default: one beside the takes)");
  cmd->add_option("--reference-pattern", o->reference_pattern,
                  "Regex whose first group in a reference file name is its style");
  cmd->add_option(
      "--style", o->given,
      "FILE=STYLE for a generated file (STYLE may be A+B, a blend, or A>B, a transition)");
  cmd->add_option("--labels", o->labels_csv, "labels.csv for the generated files");
  cmd->add_option("--label-pattern", o->pattern,
                  "Regex whose first group in a generated file name is its style");
  cmd->add_option("--feet", o->feet, "Foot joints (default: names with Foot, Toe or Ankle)")
      ->delimiter(',');
  cmd->add_option(
      "--html", o->html,
      "Page of plots to write: feet height and speed over time, speed and skate per style");
  cmd->add_option("--target-speed", o->targets.speed,
                  "Per-style target: speed within this fraction of the takes' (0.10)")
      ->check(Positive);
  cmd->add_option("--target-skate", o->targets.skate,
                  "Per-style target: skate at most this times the takes' (1.3)")
      ->check(Positive);
  cmd->add_option("--target-strides", o->targets.strides,
                  "Per-style target: strides/s within this fraction of the takes' (0: not checked)")
      ->check(NonNegative);
  cmd->add_option("--target-level-drift", o->targets.level_drift,
                  "Per-style target: no clip's feet move their ground level by more than this many "
                  "contact heights h0 (0: not checked)")
      ->check(NonNegative);
  cmd->add_flag("--json", o->json, "Machine-readable result");
  return [=]() -> int { return *cmd ? run_evaluate(*o) : -1; };
}

}  // namespace crbm::cli
