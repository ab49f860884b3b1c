// The CPU backend: Eigen for the elementwise passes and the matrix products, each split by rows
// over the backend's own threads (WorkerPool, CRBM_CPU_THREADS); OpenBLAS (cblas_sgemm) for the
// products on request (CRBM_CPU_GEMM=openblas). Always available (built into libcrbm).
#pragma once

#include <memory>

#include "crbm/backend.hpp"

namespace crbm {

/// A new CPU backend.
std::unique_ptr<Backend> create_cpu_backend();
/// The host CPU as a device (model name, threads, library versions).
DeviceInfo cpu_device_info();

}  // namespace crbm
