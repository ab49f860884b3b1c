// Registry: the built-in CPU backend and plugins found on the search path (ggml's loader).
#include "crbm/registry.hpp"

#include <dlfcn.h>
#include <strings.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <map>
#include <mutex>
#include <sstream>

#include "cpu/cpu_backend.hpp"
#include "crbm/error.hpp"
#include "crbm/impl/plugin.hpp"
#include "crbm/log.hpp"
#include "crbm/text.hpp"
#include "environment.hpp"

namespace crbm {
namespace {

struct KnownBackend {
  const char* name;
  const char* description;
  const char* plugin_file;  // nullptr: built in
};

// Every backend crbm knows. Adding a backend: a plugin exporting crbm_backend_plugin() and a
// line here (docs/backend.md, "Adding a backend").
constexpr KnownBackend kKnown[] = {
    {"cpu", "Eigen on the host's cores (OpenBLAS on request)", nullptr},
    {"opencl", "OpenCL devices: CLBlast GEMM and crbm kernels", "libcrbm-backend-opencl.so"},
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string valid_names() {
  return join_list(kKnown, ", ", [](const auto& k) { return std::string(k.name); });
}

const KnownBackend& find_known(const std::string& name) {
  const std::string key = lower(name);
  for (const auto& k : kKnown) {
    if (key == k.name) return k;
  }
  throw BackendLoadError("unknown backend '" + name + "'; valid choices: " + valid_names());
}

bool is_file(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string library_directory() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&library_directory), &info) && info.dli_fname) {
    std::string path = info.dli_fname;
    if (char* real = ::realpath(info.dli_fname, nullptr)) {
      path = real;
      std::free(real);
    }
    const auto slash = path.rfind('/');
    return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
  }
  return {};
}

}  // namespace

struct Registry::Impl {
  std::mutex mutex;
  // Loaded plugins by backend name. Never unloaded: buffers and backends hold code from them.
  std::map<std::string, const PluginInterface*> plugins;

  const PluginInterface* load(const KnownBackend& known, const std::vector<std::string>& path) {
    if (auto it = plugins.find(known.name); it != plugins.end()) return it->second;
    std::ostringstream tried;
    for (const auto& dir : path) {
      const std::string file = dir + "/" + known.plugin_file;
      if (!is_file(file)) {
        tried << "\n  " << file << ": not found";
        continue;
      }
      // The first plugin file found decides: a broken or incompatible one is reported, not
      // skipped in favour of another copy further down the path.
      log(LogLevel::kDebug, "loading backend plugin ", file);
      const auto refuse = [&](const std::string& why) {
        return BackendLoadError("backend '" + std::string(known.name) + "': plugin " + file + " " +
                                why);
      };
      void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!handle) {
        const char* why = dlerror();
        throw refuse(std::string("cannot be loaded: ") + (why ? why : "unknown dlopen error"));
      }
      auto entry = reinterpret_cast<crbm_backend_plugin_fn>(dlsym(handle, CRBM_PLUGIN_ENTRY_POINT));
      if (!entry) {
        dlclose(handle);
        throw refuse(std::string("has no ") + CRBM_PLUGIN_ENTRY_POINT + " entry point");
      }
      const PluginInterface* iface = entry();
      if (!iface || iface->abi_version != kPluginAbiVersion) {
        const std::string version = iface ? std::to_string(iface->abi_version) : "?";
        dlclose(handle);
        throw refuse("has plugin ABI version " + version + ", this libcrbm needs " +
                     std::to_string(kPluginAbiVersion) + " (rebuild the plugin with this crbm)");
      }
      if (!iface->name || lower(iface->name) != known.name || !iface->list_devices ||
          !iface->create) {
        dlclose(handle);
        throw refuse("is not a complete '" + std::string(known.name) + "' backend");
      }
      log(LogLevel::kDebug, "backend '", known.name, "' loaded from ", file);
      plugins[known.name] = iface;
      return iface;
    }
    std::string hint = "\n  (set CRBM_BACKEND_PATH to the folder that holds the plugin)";
#ifdef CRBM_NO_OPENCL_PLUGIN
    if (std::string(known.name) == "opencl")
      hint =
          "\n  (this crbm was built without its OpenCL backend, CRBM_BUILD_OPENCL=OFF: rebuild "
          "with it, or set CRBM_BACKEND_PATH to a folder that holds the plugin)";
#endif
    throw BackendLoadError("backend '" + std::string(known.name) + "' could not be loaded (" +
                           known.plugin_file + "); searched:" + tried.str() + hint);
  }
};

Registry::Registry() : impl_(std::make_unique<Impl>()) {}
Registry::~Registry() = default;

Registry& Registry::instance() {
  static Registry* registry = new Registry();  // never destroyed: plugins stay loaded
  return *registry;
}

std::vector<std::string> Registry::names() const {
  std::vector<std::string> out;
  for (const auto& k : kKnown) out.emplace_back(k.name);
  return out;
}

std::vector<std::string> Registry::plugin_search_path(const BackendOptions& options) const {
  std::vector<std::string> dirs;
  for (const auto& dir : options.plugin_path) {
    if (!dir.empty()) dirs.push_back(dir);
  }
  if (auto own = library_directory(); !own.empty()) dirs.push_back(own);
  dirs.emplace_back(CRBM_INSTALL_LIBDIR);
  // Drop repeats, keeping the first position.
  std::vector<std::string> unique;
  for (auto& d : dirs) {
    if (std::find(unique.begin(), unique.end(), d) == unique.end()) unique.push_back(d);
  }
  return unique;
}

std::vector<DeviceInfo> Registry::devices(const std::string& name, const BackendOptions& options) {
  const KnownBackend& known = find_known(name);
  if (!known.plugin_file) return {cpu_device_info(options)};
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->load(known, plugin_search_path(options))->list_devices();
}

std::vector<BackendStatus> Registry::status(const BackendOptions& options) {
  std::vector<BackendStatus> out;
  for (const auto& k : kKnown) {
    BackendStatus s;
    s.name = k.name;
    s.description = k.description;
    s.builtin = k.plugin_file == nullptr;
    try {
      s.devices = devices(k.name, options);
      s.available = !s.devices.empty();
      if (!s.available) s.reason = "no device found";
      if (s.builtin) {
        s.location = "built in";
      } else {
        Dl_info info{};
        std::lock_guard<std::mutex> lock(impl_->mutex);
        void* entry = reinterpret_cast<void*>(impl_->plugins.at(k.name)->list_devices);
        s.location = dladdr(entry, &info) && info.dli_fname ? info.dli_fname : k.plugin_file;
      }
    } catch (const Error& e) {
      s.reason = e.what();
    }
    out.push_back(std::move(s));
  }
  return out;
}

std::unique_ptr<Backend> Registry::create(const std::string& name, const BackendOptions& options) {
  const KnownBackend& known = find_known(name);
  if (!known.plugin_file) {
    log(LogLevel::kDebug, "creating the built-in cpu backend");
    return create_cpu_backend(options);
  }
  const PluginInterface* iface;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    iface = impl_->load(known, plugin_search_path(options));
  }
  return iface->create(options);
}

std::string Registry::canonical_name(const std::string& name) const {
  return find_known(name).name;
}

std::string Registry::selected_name() const {
  const std::string name = backend_name_from_env();
  if (name.empty()) return "cpu";
  try {
    return find_known(name).name;
  } catch (const BackendLoadError&) {
    throw BackendLoadError("CRBM_BACKEND='" + name +
                           "' is not a backend; valid choices: " + valid_names());
  }
}

std::unique_ptr<Backend> Registry::create_from_env() {
  const std::string name = selected_name();
  return create(name, BackendOptions::from_env());
}

void* Registry::get_proc_address(const std::string& backend, const char* proc,
                                 const BackendOptions& options) {
  const KnownBackend& known = find_known(backend);
  if (!known.plugin_file) return nullptr;
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const PluginInterface* iface = impl_->load(known, plugin_search_path(options));
  return iface->get_proc_address ? iface->get_proc_address(proc) : nullptr;
}

std::unique_ptr<Backend> create_backend_from_env() {
  return Registry::instance().create_from_env();
}

std::unique_ptr<Backend> create_backend(const std::string& name, const BackendOptions& options) {
  return Registry::instance().create(name, options);
}

}  // namespace crbm
