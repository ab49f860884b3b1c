// crbm backends: every backend crbm knows and its devices, with availability (and why not).
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "common.hpp"
#include "crbm/registry.hpp"

namespace crbm::cli {
namespace {

// crbm backends: every backend and device with availability.
int run_backends(bool json) {
  auto status = Registry::instance().status(BackendOptions::from_env());
  if (json) {
    std::cout << "[";
    for (std::size_t i = 0; i < status.size(); ++i) {
      const auto& s = status[i];
      std::cout << (i ? ", " : "") << "{\"name\": \"" << s.name
                << "\", \"available\": " << (s.available ? "true" : "false") << ", \"location\": \""
                << json_escape(s.location) << "\", \"reason\": \"" << json_escape(s.reason)
                << "\", \"devices\": [";
      for (std::size_t j = 0; j < s.devices.size(); ++j) {
        std::cout << (j ? ", " : "") << device_json(s.devices[j]);
      }
      std::cout << "]}";
    }
    std::cout << "]\n";
    return 0;
  }
  for (const auto& s : status) {
    std::printf("%-8s %-13s %s\n", s.name.c_str(), s.available ? "available" : "unavailable",
                s.description.c_str());
    for (const auto& d : s.devices) {
      std::printf("  [%d] %s\n", d.index, device_line(d).c_str());
    }
    if (!s.available) {
      std::string reason = s.reason;
      for (std::size_t p = 0; (p = reason.find('\n', p)) != std::string::npos; p += 5) {
        reason.replace(p, 1, "\n    ");
      }
      std::printf("  reason: %s\n", reason.c_str());
    } else if (!s.builtin) {
      std::printf("  plugin: %s\n", s.location.c_str());
    }
  }
  return 0;
}

}  // namespace

Runner add_backends_command(CLI::App& app) {
  auto json = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("backends", "List every backend and device, with availability");
  cmd->add_flag("--json", *json, "Machine-readable output");
  return [=]() -> int { return *cmd ? run_backends(*json) : -1; };
}

}  // namespace crbm::cli
