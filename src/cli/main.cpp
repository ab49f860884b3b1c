// The crbm command-line tool. Every failure prints "crbm: error: ..." and exits non-zero.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "commands.hpp"
#include "crbm/error.hpp"
#include "crbm/registry.hpp"
#include "crbm/version.hpp"

namespace crbm::cli {

std::string json_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out;
}

}  // namespace crbm::cli

namespace {

using crbm::cli::json_escape;

std::string device_line(const crbm::DeviceInfo& d) {
  std::string s = d.platform + " / " + d.name + " (" + d.kind;
  if (d.compute_units) s += ", " + std::to_string(d.compute_units) + " compute units";
  if (d.memory_bytes) s += ", " + std::to_string(d.memory_bytes >> 20) + " MiB";
  return s + ")";
}

std::string device_json(const crbm::DeviceInfo& d) {
  return "{\"index\": " + std::to_string(d.index) + ", \"name\": \"" + json_escape(d.name) +
         "\", \"platform\": \"" + json_escape(d.platform) + "\", \"kind\": \"" + d.kind +
         "\", \"version\": \"" + json_escape(d.version) + "\", \"compute_units\": " +
         std::to_string(d.compute_units) + ", \"memory_bytes\": " + std::to_string(d.memory_bytes) +
         "}";
}

// crbm backends: every backend and device with availability.
int run_backends(bool json) {
  auto status = crbm::Registry::instance().status();
  if (json) {
    std::cout << "[";
    for (std::size_t i = 0; i < status.size(); ++i) {
      const auto& s = status[i];
      std::cout << (i ? ", " : "") << "{\"name\": \"" << s.name << "\", \"available\": "
                << (s.available ? "true" : "false") << ", \"location\": \""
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

// crbm info: the backend and device the environment (or --backend) selects.
int run_info(const std::string& backend_override, bool json) {
  auto& registry = crbm::Registry::instance();
  auto backend =
      backend_override.empty() ? registry.create_from_env() : registry.create(backend_override);
  const crbm::DeviceInfo d = backend->device();
  if (json) {
    std::cout << "{\"version\": \"" CRBM_VERSION_STRING "\", \"backend\": \"" << backend->name()
              << "\", \"device\": " << device_json(d) << "}\n";
  } else {
    std::printf("crbm %s\nbackend: %s\ndevice:  %s\nversion: %s\n", CRBM_VERSION_STRING,
                backend->name().c_str(), device_line(d).c_str(), d.version.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"crbm: conditional RBMs, factored conditional RBMs and conditional DBNs for motion"};
  app.set_version_flag("--version", std::string(CRBM_VERSION_STRING));
  app.require_subcommand(1);
  bool json = false;
  std::string backend;

  auto* info = app.add_subcommand("info", "Show the backend and device the environment selects");
  info->add_flag("--json", json, "Machine-readable output");
  info->add_option("--backend", backend, "Override CRBM_BACKEND (cpu, opencl)");

  auto* backends = app.add_subcommand("backends", "List every backend and device, with availability");
  backends->add_flag("--json", json, "Machine-readable output");
  const crbm::cli::Runner run_data = crbm::cli::add_data_commands(app);
  std::string model_backend;
  const crbm::cli::Runner run_models = crbm::cli::add_model_commands(app, model_backend);
  const crbm::cli::Runner run_bench = crbm::cli::add_bench_commands(app, model_backend);
  const crbm::cli::Runner run_compare = crbm::cli::add_compare_command(app, model_backend);

  if (argc > 1 && argv[1][0] != '-') {
    std::string valid;
    bool known = false;
    for (const auto* sub : app.get_subcommands({})) {
      valid += (valid.empty() ? "" : ", ") + sub->get_name();
      known = known || sub->get_name() == argv[1];
    }
    if (!known) {
      std::fprintf(stderr, "crbm: error: unknown command '%s'; valid commands: %s\n", argv[1],
                   valid.c_str());
      return 1;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*info) return run_info(backend, json);
    if (*backends) return run_backends(json);
    if (const int rc = run_data(); rc >= 0) return rc;
    if (const int rc = run_models(); rc >= 0) return rc;
    if (const int rc = run_bench(); rc >= 0) return rc;
    if (const int rc = run_compare(); rc >= 0) return rc;
  } catch (const crbm::Error& e) {
    std::fprintf(stderr, "crbm: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crbm: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
