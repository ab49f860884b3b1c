// Instrumentation: what a backend counts (host-device traffic, waits, allocations, operations,
// launches, GEMM work) and the shapes of its GEMM calls, for tests and benchmarks.
#pragma once

#include <cstdint>
#include <vector>

#include "crbm/backend.hpp"
#include "crbm/export.hpp"

namespace crbm {

/// Counters of host-device traffic and work, per backend (crbm::counters(backend)).
struct BackendCounters {
  std::uint64_t uploads = 0;    ///< host -> device copies
  std::uint64_t downloads = 0;  ///< device -> host copies
  std::uint64_t waits = 0;      ///< host waits for the device (downloads, synchronize)
  std::uint64_t upload_bytes = 0;
  std::uint64_t download_bytes = 0;
  std::uint64_t allocations = 0;      ///< device buffers allocated
  std::uint64_t allocated_bytes = 0;  ///< their sizes summed (buffers are freed by their tensors)
  std::uint64_t ops = 0;              ///< operations enqueued through the public API
  std::uint64_t launches = 0;         ///< device kernel launches (GEMM calls count once)
  std::uint64_t gemm_flops = 0;       ///< 2 m n k summed over GEMM calls
};

/// One GEMM call's shape, as recorded by record_gemms() (benchmarks replay them).
struct GemmCall {
  Transpose trans_a, trans_b;
  std::int64_t m, n, k;
  float beta;
};

/// The backend's counters since it was made or since reset_counters().
CRBM_API const BackendCounters& counters(const Backend& backend);
CRBM_API void reset_counters(Backend& backend);
/// Appends the shape of every following gemm() call of `backend` to *sink (nullptr stops).
CRBM_API void record_gemms(Backend& backend, std::vector<GemmCall>* sink);

}  // namespace crbm
