// Registry: every backend crbm knows (built in or plugin), their devices, and creating one by
// name or from the environment (CRBM_BACKEND, CRBM_OPENCL_DEVICE, CRBM_BACKEND_PATH).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "crbm/backend.hpp"
#include "crbm/export.hpp"

namespace crbm {

/// One known backend and whether it can be used here.
struct BackendStatus {
  std::string name;         ///< "cpu", "opencl"
  std::string description;  ///< what it is
  bool builtin = false;     ///< compiled into libcrbm (no plugin)
  bool available = false;   ///< loads and has at least one device
  std::string location;     ///< plugin path (or "built in")
  std::string reason;       ///< why it is not available
  std::vector<DeviceInfo> devices;
};

class CRBM_API Registry {
 public:
  /// The process-wide registry. Plugins, once loaded, stay loaded for the life of the process.
  static Registry& instance();

  /// Names of every backend crbm knows, built in or not ("cpu", "opencl").
  std::vector<std::string> names() const;
  /// Status and devices of every known backend (loads plugins, creates no context).
  std::vector<BackendStatus> status();
  /// Devices of one backend. Throws BackendLoadError if the backend cannot be loaded.
  std::vector<DeviceInfo> devices(const std::string& name);
  /// A backend by name (case-insensitive) on the device chosen by `device_spec` (empty: the
  /// backend's default, e.g. CRBM_OPENCL_DEVICE). Throws BackendLoadError with the reason and
  /// never falls back to another backend.
  std::unique_ptr<Backend> create(const std::string& name, const std::string& device_spec = "");
  /// The backend the environment selects: CRBM_BACKEND (unset or empty: cpu).
  std::unique_ptr<Backend> create_from_env();
  /// The name CRBM_BACKEND selects, validated and lower-cased (throws on an unknown name).
  std::string selected_name() const;
  /// A backend-specific extra exported by a plugin, or nullptr (loads the plugin if needed).
  void* get_proc_address(const std::string& backend, const char* proc);
  /// Directories searched for plugins, in order: CRBM_BACKEND_PATH entries, the directory of
  /// libcrbm itself, the install libdir.
  std::vector<std::string> plugin_search_path() const;

  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

 private:
  Registry();
  ~Registry();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Shorthand for Registry::instance().create_from_env().
CRBM_API std::unique_ptr<Backend> create_backend_from_env();
/// Shorthand for Registry::instance().create(name, device_spec).
CRBM_API std::unique_ptr<Backend> create_backend(const std::string& name,
                                                 const std::string& device_spec = "");

}  // namespace crbm
