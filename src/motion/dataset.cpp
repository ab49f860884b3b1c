#include "crbm/motion/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/files.hpp"
#include "crbm/motion/foot_cleanup.hpp"
#include "crbm/motion/kinematics.hpp"
#include "crbm/text.hpp"

namespace crbm {
namespace fs = std::filesystem;
namespace {

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  bool quoted = false;
  for (char c : line) {
    if (c == '"')
      quoted = !quoted;
    else if (c == ',' && !quoted) {
      out.push_back(cell);
      cell.clear();
    } else if (c != '\r') {
      cell += c;
    }
  }
  out.push_back(cell);
  for (auto& s : out) {
    const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
    s = b == std::string::npos ? "" : s.substr(b, e - b + 1);
  }
  return out;
}

std::map<std::string, std::string> read_labels_csv(const std::string& path) {
  return parse_labels_csv(read_file_bytes(path), path);
}

std::string json_style(const fs::path& bvh) {
  fs::path json = bvh;
  json.replace_extension(".json");
  if (!fs::exists(json)) return {};
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file_bytes(json.string()));
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(std::string("not JSON: ") + e.what(), json.string(), 0);
  }
  if (!j.is_object() || !j.contains("style")) return {};
  if (j["style"].is_string()) return j["style"].get<std::string>();
  if (!j["style"].is_number_integer())
    throw FormatError("\"style\" is neither a name nor an index", json.string(), 0);
  const auto index = j["style"].get<long>();
  const fs::path names = bvh.parent_path() / "style_label.txt";
  if (fs::exists(names)) {
    std::istringstream in(read_file_bytes(names.string()));
    std::string name;
    for (long i = 0; std::getline(in, name); ++i) {
      if (!name.empty() && name.back() == '\r') name.pop_back();
      if (i == index) return name;
    }
    throw FormatError("style index " + std::to_string(index) + " is not in " + names.string(),
                      json.string(), 0);
  }
  return std::to_string(index);
}

}  // namespace

std::vector<std::int64_t> MotionDataset::frames_per_style() const {
  std::vector<std::int64_t> out(styles.size(), 0);
  for (const auto& t : takes) {
    if (t.style >= 0)
      out[static_cast<std::size_t>(t.style)] +=
          downsample(t.motion, pipeline.downsample_factor()).frames;
  }
  return out;
}

std::vector<HostSequence> MotionDataset::sequences() const {
  std::vector<HostSequence> out;
  for (const auto& t : takes) {
    const auto raw = pipeline.raw_features(t.motion);
    HostSequence s;
    s.name = t.name;
    s.dim = pipeline.dim();
    s.frames = pipeline.normalize(raw);
    s.rows = static_cast<std::int64_t>(s.frames.size()) / s.dim;
    if (!styles.empty()) {
      s.label_dim = static_cast<std::int64_t>(styles.size());
      s.labels.assign(static_cast<std::size_t>(s.rows * s.label_dim), 0.0f);
      for (std::int64_t f = 0; f < s.rows; ++f)
        s.labels[static_cast<std::size_t>(f * s.label_dim + t.style)] = 1.0f;
    }
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<std::int64_t> gait_cycle_starts(const Motion& motion) {
  if (motion.frames < 2) throw InvalidArgument("gait cycles: the clip has fewer than 2 frames");
  // The first joint named like an ankle, as the foot clean-up finds its legs' (its first leg's).
  const auto& joints_of = motion.skeleton.joints;
  const auto found = std::find_if(joints_of.begin(), joints_of.end(), [&](const Joint& j) {
    return !j.end_site && named_like_ankle(j.name);
  });
  if (found == joints_of.end()) {
    throw InvalidArgument(
        "gait cycles are found by a foot, and no joint is named like an ankle (Foot, Ankle): " +
        join_list(joints_of, ", ", [](const Joint& j) { return j.name; }));
  }
  const int ankle = static_cast<int>(found - joints_of.begin());
  const std::vector<double> pos = world_positions(motion);
  const BodyFrame body =
      body_frame(motion, pos, FeaturePipeline::choose_body_root(motion), {ankle});
  const std::size_t joints = motion.skeleton.joints.size();
  std::vector<double> height(static_cast<std::size_t>(motion.frames));
  for (std::size_t f = 0; f < height.size(); ++f)
    height[f] = body.up_sign * pos[(f * joints + static_cast<std::size_t>(ankle)) * 3 +
                                   static_cast<std::size_t>(body.up_axis)];
  const auto [lo, hi] = std::minmax_element(height.begin(), height.end());
  const double low = *lo + 0.2 * (*hi - *lo);
  const auto run =
      static_cast<std::int64_t>(std::max(1.0, std::round(1.0 / 6.0 / motion.frame_time)));
  std::vector<std::int64_t> out;
  std::int64_t count = 0;
  for (std::int64_t f = 0; f < motion.frames; ++f) {
    count = height[static_cast<std::size_t>(f)] <= low ? count + 1 : 0;
    if (count == run) out.push_back(f - run + 1);
  }
  return out;
}

std::vector<HostSequence> MotionDataset::blended_sequences(
    const std::vector<HostSequence>& sequences) const {
  if (styles.size() < 2) throw InvalidArgument("blended takes need at least two styles");
  if (sequences.size() != takes.size()) {
    throw InvalidArgument("blended_sequences: " + std::to_string(sequences.size()) +
                          " sequences for " + std::to_string(takes.size()) + " takes");
  }
  const std::size_t n_styles = styles.size();
  std::vector<std::vector<std::size_t>> of(n_styles);
  for (std::size_t i = 0; i < takes.size(); ++i)
    if (takes[i].style >= 0) of[static_cast<std::size_t>(takes[i].style)].push_back(i);
  const int k = pipeline.downsample_factor();
  std::vector<HostSequence> out;
  std::size_t pair = 0;
  for (std::size_t a = 0; a < n_styles; ++a) {
    for (std::size_t b = a + 1; b < n_styles; ++b, ++pair) {
      if (of[a].empty() || of[b].empty()) continue;
      const std::size_t ia = of[a][pair % of[a].size()], ib = of[b][pair % of[b].size()];
      const std::vector<std::int64_t> sa = gait_cycle_starts(downsample(takes[ia].motion, k));
      const std::vector<std::int64_t> sb = gait_cycle_starts(downsample(takes[ib].motion, k));
      const HostSequence& A = sequences[ia];
      const HostSequence& B = sequences[ib];
      const std::int64_t d = A.dim;
      HostSequence s;
      s.dim = d;
      s.label_dim = static_cast<std::int64_t>(n_styles);
      s.name = "blend " + takes[ia].name + " + " + takes[ib].name;
      // Frame x of a sequence (a fractional frame: between its two neighbours), into `row`.
      const auto frame_at = [d](const HostSequence& q, double x, std::vector<double>& row) {
        const auto f0 = static_cast<std::int64_t>(std::floor(x));
        const std::int64_t f1 = std::min(f0 + 1, q.rows - 1);
        const double u = x - static_cast<double>(f0);
        for (std::int64_t c = 0; c < d; ++c) {
          row[static_cast<std::size_t>(c)] =
              (1 - u) * q.frames[static_cast<std::size_t>(f0 * d + c)] +
              u * q.frames[static_cast<std::size_t>(f1 * d + c)];
        }
      };
      std::vector<double> ra(static_cast<std::size_t>(d)), rb(static_cast<std::size_t>(d));
      const std::size_t starts = std::min(sa.size(), sb.size());
      for (std::size_t c = 0; c + 1 < starts; ++c) {
        const auto na = static_cast<double>(sa[c + 1] - sa[c]),
                   nb = static_cast<double>(sb[c + 1] - sb[c]);
        const auto length = static_cast<std::int64_t>(std::lround(0.5 * na + 0.5 * nb));
        for (std::int64_t u = 0; u < length; ++u) {
          const double phase = static_cast<double>(u) / static_cast<double>(length);
          frame_at(A, static_cast<double>(sa[c]) + phase * na, ra);
          frame_at(B, static_cast<double>(sb[c]) + phase * nb, rb);
          for (std::size_t q = 0; q < ra.size(); ++q)
            s.frames.push_back(static_cast<float>(0.5 * ra[q] + 0.5 * rb[q]));
          for (std::size_t l = 0; l < n_styles; ++l)
            s.labels.push_back(l == a || l == b ? 0.5f : 0.0f);
          ++s.rows;
        }
      }
      if (s.rows > 0) out.push_back(std::move(s));
    }
  }
  return out;
}

std::vector<std::int32_t> MotionDataset::balanced_frames(const std::vector<HostSequence>& sequences,
                                                         int order) const {
  if (sequences.size() != takes.size()) {
    throw InvalidArgument("balanced_frames: " + std::to_string(sequences.size()) +
                          " sequences for " + std::to_string(takes.size()) + " takes");
  }
  std::vector<std::int64_t> starts(sequences.size(), 0);
  for (std::size_t i = 1; i < sequences.size(); ++i)
    starts[i] = starts[i - 1] + sequences[i - 1].rows;
  std::vector<std::int64_t> count(styles.size(), 0);
  for (std::size_t i = 0; i < takes.size(); ++i) {
    if (takes[i].style >= 0)
      count[static_cast<std::size_t>(takes[i].style)] +=
          std::max<std::int64_t>(0, sequences[i].rows - order);
  }
  const std::int64_t most = count.empty() ? 0 : *std::max_element(count.begin(), count.end());
  std::vector<std::int32_t> out;
  for (std::size_t i = 0; i < takes.size(); ++i) {
    const int s = takes[i].style;
    const std::int64_t repeat =
        s < 0 || count[static_cast<std::size_t>(s)] == 0
            ? 1
            : std::max<std::int64_t>(1, (most + count[static_cast<std::size_t>(s)] / 2) /
                                            count[static_cast<std::size_t>(s)]);
    for (std::int64_t r = 0; r < repeat; ++r) {
      for (std::int64_t t = order; t < sequences[i].rows; ++t)
        out.push_back(static_cast<std::int32_t>(starts[i] + t));
    }
  }
  return out;
}

std::pair<MotionDataset, MotionDataset> MotionDataset::split(
    const std::function<bool(const Take&)>& held_out) const {
  std::pair<MotionDataset, MotionDataset> out;
  out.first.styles = out.second.styles = styles;
  out.first.pipeline = out.second.pipeline = pipeline;
  out.first.smooth_seconds = out.second.smooth_seconds = smooth_seconds;
  for (const auto& t : takes) (held_out(t) ? out.second : out.first).takes.push_back(t);
  return out;
}

MotionDataset make_motion_dataset(std::vector<Take> takes, std::vector<std::string> styles, int k,
                                  bool children_in_heading_frame, FeatureScale scale,
                                  RootVelocity root_velocity) {
  if (takes.empty()) throw InvalidArgument("a dataset needs at least one take");
  MotionDataset d;
  d.styles = std::move(styles);
  d.pipeline = FeaturePipeline(takes[0].motion.skeleton, k,
                               FeaturePipeline::choose_body_root(takes[0].motion),
                               children_in_heading_frame, root_velocity);
  d.pipeline.set_reference(takes[0].motion);
  std::vector<std::vector<double>> raws;
  for (auto& t : takes) {
    try {
      raws.push_back(d.pipeline.raw_features(t.motion, &t.origin));
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(t.path + ": " + e.what() +
                            " (every take must share the first take's skeleton)");
    }
  }
  d.pipeline.fit(raws, scale);
  d.takes = std::move(takes);
  return d;
}

// file name -> style from a labels.csv with `file` and `style` columns.
std::map<std::string, std::string> parse_labels_csv(const std::string& text,
                                                    const std::string& source) {
  if (text.find('\0') != std::string::npos)
    throw FormatError("binary data (NUL bytes) in a labels file", source, 0);
  std::istringstream in(text);
  std::string line;
  long line_no = 0;
  int file_col = -1, style_col = -1;
  std::map<std::string, std::string> out;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto cells = split_csv_line(line);
    if (file_col < 0) {
      for (std::size_t i = 0; i < cells.size(); ++i) {
        if (cells[i] == "file") file_col = static_cast<int>(i);
        if (cells[i] == "style") style_col = static_cast<int>(i);
      }
      if (file_col < 0 || style_col < 0) {
        throw FormatError("the header needs columns 'file' and 'style'", source, line_no);
      }
      continue;
    }
    if (static_cast<int>(cells.size()) <= std::max(file_col, style_col)) {
      throw FormatError("a row with " + std::to_string(cells.size()) + " cells", source, line_no);
    }
    if (cells[static_cast<std::size_t>(file_col)].empty() ||
        cells[static_cast<std::size_t>(style_col)].empty()) {
      throw FormatError("empty file or style", source, line_no);
    }
    out[cells[static_cast<std::size_t>(file_col)]] = cells[static_cast<std::size_t>(style_col)];
  }
  if (file_col < 0) throw FormatError("no header line", source, 0);
  return out;
}

std::vector<std::string> list_bvh_files(const std::vector<std::string>& paths) {
  std::vector<std::string> files;
  for (const auto& p : paths) {
    if (fs::is_directory(p)) {
      std::vector<std::string> found;
      for (const auto& e : fs::directory_iterator(p)) {
        if (e.is_regular_file() && e.path().extension() == ".bvh")
          found.push_back(e.path().string());
      }
      std::sort(found.begin(), found.end());
      if (found.empty()) throw InvalidArgument("folder '" + p + "' holds no .bvh file");
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::is_regular_file(p)) {
      files.push_back(p);
    } else {
      throw InvalidArgument("'" + p + "' is neither a BVH file nor a folder");
    }
  }
  if (files.empty()) throw InvalidArgument("no motion files given");
  return files;
}

MotionDataset load_motion_dataset(const std::vector<std::string>& paths,
                                  const DatasetOptions& options) {
  const std::vector<std::string> files = list_bvh_files(paths);
  std::map<std::string, std::map<std::string, std::string>> csv_cache;  // folder -> labels
  std::map<std::string, std::string> explicit_csv;
  if (!options.labels_csv.empty()) explicit_csv = read_labels_csv(options.labels_csv);
  std::regex pattern;
  if (!options.pattern.empty()) {
    try {
      pattern = std::regex(options.pattern);
    } catch (const std::regex_error& e) {
      throw InvalidArgument("bad label pattern '" + options.pattern + "': " + e.what());
    }
  }
  std::vector<Take> takes;
  std::vector<std::string> names;
  for (const auto& f : files) {
    Take t;
    t.path = f;
    t.name = fs::path(f).filename().string();
    t.motion = read_bvh(f);
    try {
      t.motion = smooth_motion(t.motion, options.smooth_seconds);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(f + ": " + e.what());
    }
    std::string style;
    if (auto it = options.given.find(t.name); it != options.given.end()) style = it->second;
    if (style.empty() && !explicit_csv.empty()) {
      if (auto it = explicit_csv.find(t.name); it != explicit_csv.end()) style = it->second;
    }
    if (style.empty() && options.labels_csv.empty()) {
      const std::string folder = fs::path(f).parent_path().string();
      if (!csv_cache.count(folder)) {
        const fs::path csv = fs::path(folder.empty() ? "." : folder) / "labels.csv";
        csv_cache[folder] =
            fs::exists(csv) ? read_labels_csv(csv.string()) : std::map<std::string, std::string>{};
      }
      if (auto it = csv_cache[folder].find(t.name); it != csv_cache[folder].end())
        style = it->second;
    }
    if (style.empty()) style = json_style(f);
    if (style.empty() && !options.pattern.empty()) {
      std::smatch match;
      if (std::regex_search(t.name, match, pattern) && match.size() > 1) style = match[1].str();
    }
    names.push_back(style);
    takes.push_back(std::move(t));
  }
  const auto labelled =
      std::count_if(names.begin(), names.end(), [](const std::string& s) { return !s.empty(); });
  if (labelled != 0 && labelled != static_cast<long>(names.size())) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i].empty()) {
        throw InvalidArgument("'" + takes[i].path +
                              "' has no style label while others have (give it one in "
                              "labels.csv, a JSON beside it, a pattern or on the command line)");
      }
    }
  }
  std::vector<std::string> styles = options.styles;
  if (labelled && styles.empty()) {
    std::set<std::string> unique(names.begin(), names.end());
    styles.assign(unique.begin(), unique.end());
  }
  for (std::size_t i = 0; labelled && i < takes.size(); ++i) {
    const auto it = std::find(styles.begin(), styles.end(), names[i]);
    if (it == styles.end()) {
      throw InvalidArgument("'" + takes[i].path + "' has style '" + names[i] +
                            "', which is not one of: " + join_list(styles));
    }
    takes[i].style = static_cast<int>(it - styles.begin());
  }
  MotionDataset d = make_motion_dataset(std::move(takes), std::move(styles), options.downsample,
                                        options.children_in_heading_frame, options.feature_scale,
                                        options.root_velocity);
  d.smooth_seconds = options.smooth_seconds;
  return d;
}

}  // namespace crbm
