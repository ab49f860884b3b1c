// Text helpers shared by the library and its front ends.
#pragma once

#include <string>

namespace crbm {

/// The default of join_list's `text`: an item that already is text (std::string, const char*).
struct AsText {
  template <class T>
  std::string operator()(const T& item) const {
    return std::string(item);
  }
};

/// The items joined by `separator` ("a, b, c"; "" for none), each made text by `text(item)`:
/// the lists of valid choices in error messages, and lists kept as metadata.
///   join_list(styles)                                           // "active, elderly, ..."
///   join_list(epochs, ",", [](int e) { return std::to_string(e); })
template <class Range, class Text = AsText>
std::string join_list(const Range& items, const std::string& separator = ", ", Text text = {}) {
  std::string out;
  bool first = true;
  for (const auto& item : items) {
    if (!first) out += separator;
    out += text(item);
    first = false;
  }
  return out;
}

}  // namespace crbm
