// The CPU backend: Eigen for elementwise work, OpenBLAS (cblas_sgemm) for matrix products, OpenMP
// threads for large elementwise passes. Always available (built into libcrbm).
#pragma once

#include <memory>

#include "crbm/backend.hpp"

namespace crbm {

/// A new CPU backend.
std::unique_ptr<Backend> create_cpu_backend();
/// The host CPU as a device (model name, threads, library versions).
DeviceInfo cpu_device_info();

}  // namespace crbm
