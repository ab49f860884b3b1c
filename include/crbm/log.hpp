// Diagnostic log on stderr, controlled by CRBM_LOG=debug|info|warn|error|off (default warn).
// Traces backend loading, device choice and kernel compile times at debug level.
#pragma once

#include <sstream>
#include <string>

#include "crbm/export.hpp"

namespace crbm {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3, kOff = 4 };

/// Current threshold (read once from CRBM_LOG).
CRBM_API LogLevel log_level();
/// Writes "crbm[level]: message" to stderr if level passes the threshold.
CRBM_API void log_message(LogLevel level, const std::string& message);

namespace detail {
template <typename... Args>
std::string concat(const Args&... args) {
  std::ostringstream out;
  (out << ... << args);
  return out.str();
}
}  // namespace detail

/// log(LogLevel::kDebug, "loaded ", path, " in ", ms, " ms"): formats only when enabled.
template <typename... Args>
void log(LogLevel level, const Args&... args) {
  if (level >= log_level()) log_message(level, detail::concat(args...));
}

}  // namespace crbm
