// crbm info: the version, and the backend and device the environment (or --backend) selects.
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "common.hpp"
#include "crbm/registry.hpp"
#include "crbm/version.hpp"

namespace crbm::cli {
namespace {

// crbm info: the backend and device the environment (or --backend) selects.
int run_info(const std::string& backend_override, bool json) {
  auto& registry = Registry::instance();
  auto backend = backend_override.empty()
                     ? registry.create_from_env()
                     : registry.create(backend_override, BackendOptions::from_env());
  const DeviceInfo d = backend->device();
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

Runner add_info_command(CLI::App& app, std::string& backend_name) {
  auto json = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("info", "Show the backend and device the environment selects");
  cmd->add_flag("--json", *json, "Machine-readable output");
  cmd->add_option("--backend", backend_name, "Override CRBM_BACKEND (cpu, opencl)");
  return [=, &backend_name]() -> int { return *cmd ? run_info(backend_name, *json) : -1; };
}

}  // namespace crbm::cli
