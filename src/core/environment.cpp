// BackendOptions::from_env: the one place where crbm reads the variables that set up a backend.
#include "environment.hpp"

#include <cstdlib>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/registry.hpp"
#include "crbm/text.hpp"

namespace crbm {
namespace {

std::string get(const char* name) {
  const char* value = std::getenv(name);
  return value ? value : "";
}

void check_choice(const char* variable, const std::string& value,
                  std::initializer_list<const char*> choices) {
  if (value.empty()) return;
  for (const char* c : choices) {
    if (value == c) return;
  }
  throw InvalidArgument(std::string(variable) + "='" + value +
                        "' is not one of: " + join_list(choices));
}

}  // namespace

std::string backend_name_from_env() { return get("CRBM_BACKEND"); }

BackendOptions BackendOptions::from_env() {
  BackendOptions o;
  o.device = get("CRBM_OPENCL_DEVICE");
  o.cpu_gemm = get("CRBM_CPU_GEMM");
  check_choice("CRBM_CPU_GEMM", o.cpu_gemm, {"auto", "eigen", "xsmm", "openblas"});
  if (const std::string threads = get("CRBM_CPU_THREADS"); !threads.empty()) {
    char* end = nullptr;
    const long n = std::strtol(threads.c_str(), &end, 10);
    if (*end != '\0' || n < 1 || n > 256) {
      throw InvalidArgument("CRBM_CPU_THREADS='" + threads +
                            "' is not a thread count: use 1 to 256");
    }
    o.cpu_threads = static_cast<int>(n);
  }
  o.opencl_gemm = get("CRBM_OPENCL_GEMM");
  check_choice("CRBM_OPENCL_GEMM", o.opencl_gemm, {"auto", "crbm", "clblast"});
  o.clblast_tuning = get("CRBM_CLBLAST_TUNING") != "0";
  o.kernel_cache_dir = get("CRBM_CL_CACHE_DIR");
  std::stringstream path(get("CRBM_BACKEND_PATH"));
  for (std::string dir; std::getline(path, dir, ':');) {
    if (!dir.empty()) o.plugin_path.push_back(dir);
  }
  return o;
}

}  // namespace crbm
