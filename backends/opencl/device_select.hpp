// Enumerating OpenCL devices and choosing one from a CRBM_OPENCL_DEVICE specification:
//   "<platform substring>:<CPU|GPU|ACCELERATOR|ALL>:<index or name substring>"
// Every part may be empty or left out ("", "pocl", ":GPU", "::1", "nvidia:GPU:A100"). Without a
// specification the most capable device wins: GPU before accelerator before CPU, then more
// compute units (capabilities, never vendors).
#pragma once

#include <string>
#include <vector>

#include "cl_common.hpp"
#include "crbm/backend.hpp"

namespace crbm::opencl {

struct DeviceEntry {
  cl_platform_id platform;
  cl_device_id device;
  DeviceInfo info;
};

/// Every device of every platform, in platform order (no contexts are created).
std::vector<DeviceEntry> enumerate_devices();
/// DeviceInfo of one device.
DeviceInfo describe_device(cl_device_id device, int index);
/// The device `spec` selects. Throws BackendLoadError listing the platforms and devices found.
DeviceEntry select_device(const std::string& spec);

}  // namespace crbm::opencl
