// The CPU backend: Eigen for the elementwise passes and the matrix products, each split by rows
// over the backend's own threads (WorkerPool, CRBM_CPU_THREADS); OpenBLAS (cblas_sgemm) for the
// products on request (CRBM_CPU_GEMM=openblas). Always available (built into libcrbm).
#pragma once

#include <memory>

#include "crbm/backend.hpp"
#include "crbm/registry.hpp"

namespace crbm {

/// A new CPU backend set up by `options` (cpu_gemm, cpu_threads). InvalidArgument for a bad
/// choice.
std::unique_ptr<Backend> create_cpu_backend(const BackendOptions& options);
/// The host CPU as a device (model name, the threads `options` give, library versions).
DeviceInfo cpu_device_info(const BackendOptions& options);

}  // namespace crbm
