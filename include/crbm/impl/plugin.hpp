// The ABI between libcrbm and a backend plugin (a MODULE library loaded with dlopen).
//
// A plugin exports one extern "C" function, crbm_backend_plugin(), returning a static
// PluginInterface. libcrbm refuses a plugin whose abi_version differs from its own. The interface
// passes C++ types, so a plugin must be built with the same crbm headers and C++ runtime; bump
// kPluginAbiVersion whenever Backend, BackendImplementation, Tensor, Buffer or this struct changes.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "crbm/impl/backend_impl.hpp"
#include "crbm/registry.hpp"

namespace crbm {

constexpr std::uint32_t kPluginAbiVersion = 6;

struct PluginInterface {
  std::uint32_t abi_version;
  const char* name;         ///< backend name, e.g. "opencl"
  const char* description;  ///< one line for `crbm backends`
  /// Devices this backend can use, without creating contexts. Throws BackendLoadError when the
  /// backend cannot run at all here (e.g. no OpenCL platform), with the reason.
  std::vector<DeviceInfo> (*list_devices)();
  /// A backend set up by `options` (its device, GEMM choice, kernel cache, ...); a plugin reads
  /// no environment variable of crbm's. Throws BackendLoadError / DeviceError / InvalidArgument.
  std::unique_ptr<Backend> (*create)(const BackendOptions& options);
  /// Backend-specific extras by name (e.g. creating from a host's OpenCL handles), or nullptr.
  void* (*get_proc_address)(const char* name);
};

}  // namespace crbm

extern "C" {
/// The entry point every backend plugin exports.
typedef const crbm::PluginInterface* (*crbm_backend_plugin_fn)();
}

#define CRBM_PLUGIN_ENTRY_POINT "crbm_backend_plugin"
