// A hand-written BVH parser: a line-aware tokenizer over the whole buffer, a recursive
// hierarchy reader, and a frame reader that checks every row against the channel count.
#include "crbm/motion/bvh.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <functional>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/files.hpp"

namespace crbm {
namespace {

constexpr int kMaxJoints = 10000;
constexpr int kMaxDepth = 1000;
constexpr double kAbsurd = 1e7;  // larger values are not motion capture

const char* const kChannelNames[] = {"Xposition", "Yposition", "Zposition",
                                     "Xrotation", "Yrotation", "Zrotation"};

class Lexer {
 public:
  Lexer(const std::string& text, const std::string& source) : text_(text), source_(source) {}

  [[noreturn]] void fail(const std::string& what, long line = -1) const {
    throw FormatError(what, source_, line < 0 ? line_ : line);
  }
  long line() const { return line_; }
  bool at_end() {
    skip_space();
    return pos_ >= text_.size();
  }
  // Next whitespace-separated token ("" at the end).
  std::string_view next() {
    skip_space();
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    token_line_ = line_;
    return std::string_view(text_).substr(start, pos_ - start);
  }
  long token_line() const { return token_line_; }
  void expect(std::string_view want) {
    const auto got = next();
    if (got != want) {
      fail("expected '" + std::string(want) + "', found " +
               (got.empty() ? std::string("the end of the file") : "'" + std::string(got) + "'"),
           token_line_);
    }
  }
  double number(const char* what) {
    const auto tok = next();
    double v = 0;
    const auto res = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (tok.empty() || res.ec != std::errc() || res.ptr != tok.data() + tok.size()) {
      fail(std::string("expected a number for ") + what + ", found " +
               (tok.empty() ? std::string("the end of the file")
                            : "'" + std::string(tok.substr(0, 40)) + "'"),
           token_line_);
    }
    if (!std::isfinite(v) || std::fabs(v) > kAbsurd)
      fail(std::string(what) + " is not a sane number", token_line_);
    return v;
  }
  // The rest of the current line (for "Frame Time:" and frame rows).
  std::string_view rest_of_line() {
    const std::size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    std::string_view s = std::string_view(text_).substr(start, pos_ - start);
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
    return s;
  }
  void skip_space() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  // Skips spaces and tabs but not line ends.
  void skip_blank() {
    while (pos_ < text_.size() &&
           (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\r'))
      ++pos_;
  }

 private:
  static bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
  }
  const std::string& text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  long line_ = 1;
  long token_line_ = 1;
};

void read_joint(Lexer& lx, Skeleton& sk, int parent, const std::string& name, int depth) {
  if (depth > kMaxDepth) lx.fail("the hierarchy is nested too deeply");
  if (static_cast<int>(sk.joints.size()) >= kMaxJoints) lx.fail("more than 10000 joints");
  Joint j;
  j.name = name;
  j.parent = parent;
  const int index = static_cast<int>(sk.joints.size());
  lx.expect("{");
  lx.expect("OFFSET");
  for (auto& o : j.offset) o = lx.number("OFFSET");
  j.first_channel = sk.channel_count;
  sk.joints.push_back(j);
  auto tok = lx.next();
  if (tok == "CHANNELS") {
    const double n = lx.number("the channel count");
    if (n < 0 || n > 6 || n != std::floor(n))
      lx.fail("a joint has 0 to 6 channels, not " + std::to_string(n), lx.token_line());
    std::vector<Channel> channels;
    for (int c = 0; c < static_cast<int>(n); ++c) {
      const auto cname = lx.next();
      int found = -1;
      for (int k = 0; k < 6; ++k) {
        if (cname == kChannelNames[k]) found = k;
      }
      if (found < 0) {
        lx.fail("unknown channel '" + std::string(cname.substr(0, 40)) +
                    "' (valid: Xposition Yposition Zposition Xrotation Yrotation Zrotation)",
                lx.token_line());
      }
      for (Channel prev : channels) {
        if (static_cast<int>(prev) == found)
          lx.fail("channel " + std::string(cname) + " repeats", lx.token_line());
      }
      channels.push_back(static_cast<Channel>(found));
    }
    sk.joints[static_cast<std::size_t>(index)].channels = channels;
    sk.channel_count += static_cast<int>(channels.size());
    tok = lx.next();
  }
  while (tok != "}") {
    if (tok == "JOINT") {
      const auto child = lx.next();
      if (child.empty() || child == "{") lx.fail("JOINT without a name", lx.token_line());
      read_joint(lx, sk, index, std::string(child), depth + 1);
    } else if (tok == "End") {
      lx.expect("Site");
      Joint e;
      e.name = sk.joints[static_cast<std::size_t>(index)].name + "_End";
      e.parent = index;
      e.end_site = true;
      e.first_channel = sk.channel_count;
      lx.expect("{");
      lx.expect("OFFSET");
      for (auto& o : e.offset) o = lx.number("OFFSET");
      lx.expect("}");
      sk.joints.push_back(e);
    } else {
      lx.fail(tok.empty() ? "the hierarchy ends early (missing '}')"
                          : "expected JOINT, End Site or '}', found '" +
                                std::string(tok.substr(0, 40)) + "'",
              lx.token_line());
    }
    tok = lx.next();
  }
}

}  // namespace

const char* channel_name(Channel c) { return kChannelNames[static_cast<int>(c)]; }

int Skeleton::find(const std::string& name) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int Skeleton::joint_count() const {
  int n = 0;
  for (const auto& j : joints) n += !j.end_site;
  return n;
}

std::string Skeleton::rotation_order(int joint) const {
  std::string order;
  for (Channel c : joints[static_cast<std::size_t>(joint)].channels) {
    if (is_rotation(c)) order += static_cast<char>('X' + channel_axis(c));
  }
  return order;
}

Motion parse_bvh(const std::string& text, const std::string& source) {
  Lexer lx(text, source);
  Motion m;
  if (text.find('\0') != std::string::npos) lx.fail("binary data (NUL bytes) in a BVH file", 0);
  lx.expect("HIERARCHY");
  lx.expect("ROOT");
  const auto root = lx.next();
  if (root.empty() || root == "{") lx.fail("ROOT without a name", lx.token_line());
  read_joint(lx, m.skeleton, -1, std::string(root), 0);
  if (m.skeleton.channel_count == 0) lx.fail("the hierarchy has no channels");
  lx.expect("MOTION");
  lx.expect("Frames:");
  const double frames = lx.number("Frames");
  if (frames < 0 || frames != std::floor(frames) || frames > 1e8)
    lx.fail("bad frame count", lx.token_line());
  m.frames = static_cast<std::int64_t>(frames);
  lx.expect("Frame");
  lx.expect("Time:");
  m.frame_time = lx.number("Frame Time");
  if (!(m.frame_time > 0) || m.frame_time > 10)
    lx.fail("Frame Time must be a positive number of seconds", lx.token_line());
  lx.rest_of_line();
  const int channels = m.skeleton.channel_count;
  m.values.reserve(static_cast<std::size_t>(m.frames * channels));
  for (std::int64_t f = 0; f < m.frames; ++f) {
    // Skip blank lines between rows.
    std::string_view row;
    long row_line = 0;
    do {
      if (lx.at_end()) {
        lx.fail("the file ends after " + std::to_string(f) + " of " + std::to_string(m.frames) +
                " frames");
      }
      lx.skip_blank();
      row_line = lx.line();
      row = lx.rest_of_line();
    } while (row.find_first_not_of(" \t\r") == std::string_view::npos);
    const char* p = row.data();
    const char* end = row.data() + row.size();
    int count = 0;
    while (true) {
      while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
      if (p >= end) break;
      double v = 0;
      const auto res = std::from_chars(p, end, v);
      if (res.ec != std::errc()) {
        const char* q = p;
        while (q < end && *q != ' ' && *q != '\t') ++q;
        lx.fail("frame " + std::to_string(f + 1) + ": '" +
                    std::string(p, static_cast<std::size_t>(std::min<std::ptrdiff_t>(q - p, 40))) +
                    "' is not a number",
                row_line);
      }
      if (!std::isfinite(v) || std::fabs(v) > kAbsurd) {
        lx.fail("frame " + std::to_string(f + 1) + ": value " +
                    std::string(p, static_cast<std::size_t>(res.ptr - p)) +
                    " is NaN, infinite or absurd",
                row_line);
      }
      if (count < channels) m.values.push_back(v);
      ++count;
      p = res.ptr;
    }
    if (count != channels) {
      lx.fail("frame " + std::to_string(f + 1) + " has " + std::to_string(count) +
                  " values; the hierarchy has " + std::to_string(channels) + " channels",
              row_line);
    }
  }
  if (!lx.at_end()) {
    lx.fail("more frame rows than the " + std::to_string(m.frames) + " frames the header declares");
  }
  return m;
}

Motion read_bvh(const std::string& path) { return parse_bvh(read_file_bytes(path), path); }

std::string format_bvh(const Motion& m, int precision) {
  std::string out;
  out.reserve(static_cast<std::size_t>(m.values.size() * 12 + 4096));
  const auto& js = m.skeleton.joints;
  char buf[64];
  const auto num = [&](double v) {
    const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, precision);
    out.append(buf, static_cast<std::size_t>(res.ptr - buf));
  };
  // Children of each joint, in file order.
  std::vector<std::vector<int>> children(js.size());
  for (std::size_t i = 0; i < js.size(); ++i) {
    if (js[i].parent >= 0)
      children[static_cast<std::size_t>(js[i].parent)].push_back(static_cast<int>(i));
  }
  std::function<void(int, int)> write = [&](int j, int depth) {
    const std::string tabs(static_cast<std::size_t>(depth), '\t');
    const Joint& joint = js[static_cast<std::size_t>(j)];
    if (joint.end_site) {
      out += tabs + "End Site\n";
    } else {
      out += tabs + (joint.parent < 0 ? "ROOT " : "JOINT ") + joint.name + "\n";
    }
    out += tabs + "{\n" + tabs + "\tOFFSET";
    for (double o : joint.offset) {
      out += ' ';
      num(o);
    }
    out += '\n';
    if (!joint.end_site && !joint.channels.empty()) {
      out += tabs + "\tCHANNELS " + std::to_string(joint.channels.size());
      for (Channel c : joint.channels) out += std::string(" ") + channel_name(c);
      out += '\n';
    }
    for (int c : children[static_cast<std::size_t>(j)]) write(c, depth + 1);
    out += tabs + "}\n";
  };
  out += "HIERARCHY\n";
  write(0, 0);
  out += "MOTION\nFrames: " + std::to_string(m.frames) + "\nFrame Time: ";
  num(m.frame_time);
  out += '\n';
  const int channels = m.skeleton.channel_count;
  for (std::int64_t f = 0; f < m.frames; ++f) {
    for (int c = 0; c < channels; ++c) {
      if (c) out += ' ';
      num(m.value(f, c));
    }
    out += '\n';
  }
  return out;
}

void write_bvh(const std::string& path, const Motion& motion, int precision) {
  write_file_atomically(path, format_bvh(motion, precision));
}

}  // namespace crbm
