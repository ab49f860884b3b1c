// The one op-test harness shared by every backend. Test programs are run once per backend
// (CTest names cpu.* / opencl.*) with --backend NAME; tests reach the backend through
// CRBM_BACKEND_UNDER_TEST, which reports a skip ("CRBM_SKIP:") where the backend cannot run here,
// or fails when CRBM_REQUIRE_OPENCL=1 (CI).
#pragma once

#include <catch2/catch.hpp>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "crbm/backend.hpp"

namespace crbm::test {

/// Name given with --backend (default: cpu).
const std::string& backend_name();
/// The backend under test, created once per process; nullptr after reporting a skip.
Backend* backend_or_skip();
/// A second backend by name for cross-backend tests (nullptr after reporting a skip).
Backend* named_backend_or_skip(const std::string& name);

/// Deterministic test data: n values uniform in [lo, hi).
std::vector<float> random_values(std::size_t n, std::uint32_t seed, float lo = -1.0f,
                                 float hi = 1.0f);

/// A tensor on `be` holding `values` (rows x cols).
Tensor make_tensor(Backend& be, std::int64_t rows, std::int64_t cols,
                   const std::vector<float>& values);

/// A fresh folder under /tmp, removed with its contents when the object goes.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "test");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  /// path() + "/" + name
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

}  // namespace crbm::test

/// Declares `be` (Backend&) for the backend under test, or returns from the test after a skip.
#define CRBM_BACKEND_UNDER_TEST(be)                            \
  ::crbm::Backend* be##_ptr = ::crbm::test::backend_or_skip(); \
  if (!be##_ptr) return;                                       \
  ::crbm::Backend& be = *be##_ptr
