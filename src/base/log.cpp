#include "crbm/log.hpp"

#include <strings.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>

namespace crbm {

LogLevel log_level() {
  static const LogLevel level = [] {
    const char* env = std::getenv("CRBM_LOG");
    if (!env || !*env) return LogLevel::kWarn;
    if (!strcasecmp(env, "debug")) return LogLevel::kDebug;
    if (!strcasecmp(env, "info")) return LogLevel::kInfo;
    if (!strcasecmp(env, "warn") || !strcasecmp(env, "warning")) return LogLevel::kWarn;
    if (!strcasecmp(env, "error")) return LogLevel::kError;
    if (!strcasecmp(env, "off") || !strcasecmp(env, "none")) return LogLevel::kOff;
    std::fprintf(stderr, "crbm[warn]: CRBM_LOG=%s is not one of debug, info, warn, error, off\n",
                 env);
    return LogLevel::kWarn;
  }();
  return level;
}

void log_message(LogLevel level, const std::string& message) {
  static std::mutex mutex;
  static const char* names[] = {"debug", "info", "warn", "error", "off"};
  std::lock_guard<std::mutex> lock(mutex);
  std::fprintf(stderr, "crbm[%s]: %s\n", names[static_cast<int>(level)], message.c_str());
}

}  // namespace crbm
