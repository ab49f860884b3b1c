// The plots of `crbm evaluate --html`: inline SVG, no script, no external file.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/motion_quality.hpp"

namespace crbm {
namespace {

const char* const kReal = "#4f8fd8";
const char* const kGenerated = "#e8883a";

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// Two series over time in one plot (w x h pixels), sharing the vertical scale.
std::string line_plot(const std::string& title, const std::vector<double>& real,
                      const std::vector<double>& gen, double seconds_per_sample) {
  const double w = 420, h = 140, pad = 28;
  double hi = 0;
  for (double v : real) hi = std::max(hi, v);
  for (double v : gen) hi = std::max(hi, v);
  if (!(hi > 0)) hi = 1;
  const std::size_t n = std::max(real.size(), gen.size());
  std::ostringstream svg;
  svg << "<svg width=\"" << w << "\" height=\"" << h << "\"><text x=\"4\" y=\"12\">"
      << escape(title) << " (max " << number(hi) << ", "
      << number(static_cast<double>(n) * seconds_per_sample) << " s)</text>";
  for (const auto& [series, colour] :
       {std::pair<const std::vector<double>*, const char*>{&real, kReal}, {&gen, kGenerated}}) {
    if (series->empty()) continue;
    svg << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"1.2\" points=\"";
    for (std::size_t i = 0; i < series->size(); ++i) {
      const double x = pad + (w - 2 * pad) * static_cast<double>(i) /
                                 static_cast<double>(std::max<std::size_t>(1, n - 1));
      const double y = h - 8 - (h - 30) * (*series)[i] / hi;
      svg << number(x) << "," << number(y) << " ";
    }
    svg << "\"/>";
  }
  svg << "</svg>";
  return svg.str();
}

// Bars per style: real and generated side by side.
std::string bars(const std::string& title, const std::vector<std::string>& names,
                 const std::vector<double>& real, const std::vector<double>& gen) {
  const double w = 60.0 * static_cast<double>(names.size()) + 40, h = 170;
  double hi = 0;
  for (double v : real) hi = std::max(hi, v);
  for (double v : gen) hi = std::max(hi, v);
  if (!(hi > 0)) hi = 1;
  std::ostringstream svg;
  svg << "<svg width=\"" << w << "\" height=\"" << h << "\"><text x=\"4\" y=\"12\">"
      << escape(title) << "</text>";
  for (std::size_t i = 0; i < names.size(); ++i) {
    const double x = 30 + 60.0 * static_cast<double>(i);
    for (int k = 0; k < 2; ++k) {
      const double v = (k == 0 ? real : gen)[i], bh = (h - 50) * v / hi;
      svg << "<rect x=\"" << number(x + 22 * k) << "\" y=\"" << number(h - 30 - bh)
          << "\" width=\"20\" height=\"" << number(bh) << "\" fill=\""
          << (k == 0 ? kReal : kGenerated) << "\"><title>" << number(v) << "</title></rect>";
    }
    svg << "<text x=\"" << number(x) << "\" y=\"" << number(h - 14) << "\" font-size=\"10\">"
        << escape(names[i].substr(0, 10)) << "</text>";
  }
  svg << "</svg>";
  return svg.str();
}

const LabelledClip* first_of(const std::vector<LabelledClip>& clips, const std::string& style) {
  for (const auto& c : clips) {
    if (c.style == style) return &c;
  }
  return nullptr;
}

}  // namespace

std::string quality_page_html(const QualityReport& report,
                              const std::vector<LabelledClip>& generated,
                              const std::vector<LabelledClip>& reference,
                              const MotionQualityOptions& given_options) {
  MotionQualityOptions options = given_options;  // one figure for every clip, as evaluate_motion
  if (options.body_root < 0)
    options.body_root = report.body_root >= 0 ? report.body_root : reference_body_root(reference);
  std::ostringstream page;
  page << "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>crbm "
          "evaluate</title><style>"
          "body{font:13px "
          "sans-serif;background:#fafafa;color:#222;margin:16px}svg{background:#fff;border:1px "
          "solid #ddd;"
          "margin:4px}h2{font-size:15px;margin:18px 0 4px}.real{color:"
       << kReal << "}.gen{color:" << kGenerated
       << "}</style></head><body><h1>crbm evaluate</h1><p><span class=\"real\">"
       << "&#9632; real</span> &nbsp; <span class=\"gen\">&#9632; generated</span>. "
       << report.clips << " generated clips; " << report.recognised
       << " recognised; mean |speed error| " << number(100 * report.mean_abs_speed_error)
       << "%; mean skate ratio " << number(report.mean_skate_ratio) << "; longest freeze "
       << number(report.longest_freeze) << " s.</p>";
  std::vector<std::string> names;
  std::vector<double> real_speed, gen_speed, real_skate, gen_skate, real_planted, gen_planted;
  for (const StyleQuality& q : report.styles) {
    names.push_back(q.style);
    real_speed.push_back(q.reference_root_speed);
    gen_speed.push_back(q.root_speed);
    real_skate.push_back(q.reference_foot_skate);
    gen_skate.push_back(q.foot_skate);
    real_planted.push_back(q.reference_planted_speed);
    gen_planted.push_back(q.planted_speed);
  }
  page << bars("root speed per style", names, real_speed, gen_speed)
       << bars("foot skate per style", names, real_skate, gen_skate)
       << bars("planted foot speed per style", names, real_planted, gen_planted);
  for (const StyleQuality& q : report.styles) {
    const LabelledClip* g = first_of(generated, q.style);
    const LabelledClip* r = first_of(reference, q.style);
    if (!g || !r) continue;
    const MotionMeasures mg = measure_motion(g->motion, options),
                         mr = measure_motion(r->motion, options);
    page << "<h2>" << escape(q.style) << ": " << escape(g->name) << " against " << escape(r->name)
         << "</h2>";
    if (!mg.finite || mg.feet.empty() || mr.feet.empty()) {
      page << "<p>not finite: nothing to plot</p>";
      continue;
    }
    // The first foot, over at most 10 seconds of each.
    const auto clip = [](const std::vector<double>& v, double dt) {
      const std::size_t n = std::min(v.size(), static_cast<std::size_t>(std::lround(10.0 / dt)));
      return std::vector<double>(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n));
    };
    const std::string foot =
        g->motion.skeleton.joints[static_cast<std::size_t>(mg.feet.front())].name;
    const double dt = g->motion.frame_time;
    page << line_plot(foot + " height", clip(mr.foot_height.front(), r->motion.frame_time),
                      clip(mg.foot_height.front(), dt), dt)
         << line_plot(foot + " horizontal speed", clip(mr.foot_speed.front(), r->motion.frame_time),
                      clip(mg.foot_speed.front(), dt), dt);
  }
  page << "</body></html>\n";
  return page.str();
}

}  // namespace crbm
