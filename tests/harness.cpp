#include "harness.hpp"

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>

#include "crbm/error.hpp"
#include "crbm/registry.hpp"

namespace crbm::test {

std::string g_backend_name = "cpu";  // set by test_main.cpp from --backend

const std::string& backend_name() { return g_backend_name; }

Backend* named_backend_or_skip(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Backend>> backends;
  static std::map<std::string, std::string> failures;
  if (auto it = backends.find(name); it != backends.end()) return it->second.get();
  if (failures.count(name) == 0) {
    try {
      backends[name] = create_backend(
          name, BackendOptions::from_env());  // CRBM_CL_CACHE_DIR, CRBM_OPENCL_GEMM, ...
      return backends[name].get();
    } catch (const BackendLoadError& e) {
      failures[name] = e.what();
    }
  }
  const char* require = std::getenv("CRBM_REQUIRE_OPENCL");
  if (name == "cpu" || (require && std::string(require) == "1")) {
    FAIL("backend '" << name << "' is required here but cannot be created: " << failures[name]);
  }
  WARN("CRBM_SKIP: backend '" << name << "' is not available here: " << failures[name]);
  return nullptr;
}

Backend* backend_or_skip() { return named_backend_or_skip(g_backend_name); }

std::vector<float> random_values(std::size_t n, std::uint32_t seed, float lo, float hi) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<float> dist(lo, hi);
  std::vector<float> out(n);
  for (auto& v : out) v = dist(gen);
  return out;
}

Tensor make_tensor(Backend& be, std::int64_t rows, std::int64_t cols,
                   const std::vector<float>& values) {
  Tensor t = be.alloc(rows, cols);
  be.upload(t, values.data(), values.size());
  return t;
}

TempDir::TempDir(const std::string& tag) {
  std::string name = "/tmp/crbm-" + tag + "-XXXXXX";
  if (!::mkdtemp(name.data())) throw std::runtime_error("mkdtemp failed for " + name);
  path_ = name;
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

}  // namespace crbm::test
