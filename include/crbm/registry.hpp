// Registry: every backend crbm knows (built in or plugin), their devices, and creating one by
// name with BackendOptions. The environment (CRBM_BACKEND, CRBM_OPENCL_DEVICE, CRBM_CPU_GEMM, ...)
// is read in one place, BackendOptions::from_env(), which create_backend_from_env() uses.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "crbm/backend.hpp"
#include "crbm/export.hpp"

namespace crbm {

/// How a backend is set up: the one channel of configuration from a program (or from the
/// environment, through from_env()) to the registry and the backends. Empty or 0: the default.
struct CRBM_API BackendOptions {
  /// The device, for backends with several (opencl), as
  /// "<platform substring>:<CPU|GPU|ACCELERATOR|ALL>:<index or name substring>", any part may
  /// be empty (CRBM_OPENCL_DEVICE). Empty: the backend's default device.
  std::string device;
  /// cpu: whose GEMM runs the products: "auto" (the default: libxsmm's kernels for every product
  /// they take where crbm was built with libxsmm, Eigen for the rest), "xsmm" (the same, refused
  /// without libxsmm), "eigen" or "openblas" (CRBM_CPU_GEMM).
  std::string cpu_gemm;
  /// cpu: worker threads, 1 to 256 (CRBM_CPU_THREADS); 0: the CPUs this process may run on, at
  /// most 8.
  int cpu_threads = 0;
  /// opencl: whose GEMM runs the products: "auto" (crbm's kernels on CPU devices, CLBlast on
  /// others), "crbm" or "clblast" (CRBM_OPENCL_GEMM).
  std::string opencl_gemm;
  /// opencl: apply the stored CLBlast tuning for known devices (CRBM_CLBLAST_TUNING=0: false).
  bool clblast_tuning = true;
  /// opencl: a folder for compiled kernel binaries (CRBM_CL_CACHE_DIR); empty: no disk cache.
  std::string kernel_cache_dir;
  /// Folders searched for backend plugins before libcrbm's own folder and the install libdir
  /// (CRBM_BACKEND_PATH, ':'-separated).
  std::vector<std::string> plugin_path;

  /// The options the environment gives. InvalidArgument naming the variable and its valid
  /// values when one is malformed (e.g. CRBM_CPU_THREADS=zero).
  static BackendOptions from_env();
};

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
  /// Status and devices of every known backend (loads plugins from `options.plugin_path` first,
  /// creates no context).
  std::vector<BackendStatus> status(const BackendOptions& options = {});
  /// Devices of one backend. Throws BackendLoadError if the backend cannot be loaded.
  std::vector<DeviceInfo> devices(const std::string& name, const BackendOptions& options = {});
  /// A backend by name (case-insensitive) set up by `options`. Reads no environment variable.
  /// Throws BackendLoadError with the reason and never falls back to another backend;
  /// InvalidArgument for a bad option.
  std::unique_ptr<Backend> create(const std::string& name, const BackendOptions& options = {});
  /// The backend the environment selects: CRBM_BACKEND (unset or empty: cpu), set up by
  /// BackendOptions::from_env().
  std::unique_ptr<Backend> create_from_env();
  /// The name CRBM_BACKEND selects, validated and lower-cased (BackendLoadError naming the
  /// valid choices for an unknown name).
  std::string selected_name() const;
  /// The name, validated and lower-cased (BackendLoadError naming the valid choices).
  std::string canonical_name(const std::string& name) const;
  /// A backend-specific extra exported by a plugin, or nullptr (loads the plugin if needed).
  void* get_proc_address(const std::string& backend, const char* proc,
                         const BackendOptions& options = {});
  /// Directories searched for plugins, in order: `options.plugin_path`, the directory of
  /// libcrbm itself, the install libdir.
  std::vector<std::string> plugin_search_path(const BackendOptions& options = {}) const;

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
/// Shorthand for Registry::instance().create(name, options).
CRBM_API std::unique_ptr<Backend> create_backend(const std::string& name,
                                                 const BackendOptions& options = {});

}  // namespace crbm
