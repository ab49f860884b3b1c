#include "device_select.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <mutex>
#include <sstream>

#include "crbm/error.hpp"
#include "crbm/log.hpp"

namespace crbm::opencl {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool contains(const std::string& haystack, const std::string& needle) {
  return lower(haystack).find(lower(needle)) != std::string::npos;
}

int kind_rank(const std::string& kind) {
  if (kind == "GPU") return 0;
  if (kind == "ACCELERATOR") return 1;
  if (kind == "CPU") return 2;
  return 3;
}

std::string listing(const std::vector<DeviceEntry>& all) {
  std::ostringstream out;
  if (all.empty()) return " none";
  for (const auto& e : all) {
    out << "\n  [" << e.info.index << "] " << e.info.platform << " : " << e.info.kind << " : "
        << e.info.name;
  }
  return out.str();
}

}  // namespace

DeviceInfo describe_device(cl_device_id device, int index) {
  DeviceInfo info;
  info.backend = "opencl";
  info.index = index;
  info.name = device_string(device, CL_DEVICE_NAME);
  cl_platform_id platform = nullptr;
  clGetDeviceInfo(device, CL_DEVICE_PLATFORM, sizeof platform, &platform, nullptr);
  info.platform = platform ? platform_string(platform, CL_PLATFORM_NAME) : std::string();
  cl_device_type type = 0;
  clGetDeviceInfo(device, CL_DEVICE_TYPE, sizeof type, &type, nullptr);
  info.kind = (type & CL_DEVICE_TYPE_GPU)           ? "GPU"
              : (type & CL_DEVICE_TYPE_ACCELERATOR) ? "ACCELERATOR"
              : (type & CL_DEVICE_TYPE_CPU)         ? "CPU"
                                                    : "OTHER";
  cl_uint units = 0;
  clGetDeviceInfo(device, CL_DEVICE_MAX_COMPUTE_UNITS, sizeof units, &units, nullptr);
  info.compute_units = static_cast<int>(units);
  cl_ulong memory = 0;
  clGetDeviceInfo(device, CL_DEVICE_GLOBAL_MEM_SIZE, sizeof memory, &memory, nullptr);
  info.memory_bytes = memory;
  info.version = device_string(device, CL_DEVICE_VERSION) + ", driver " +
                 device_string(device, CL_DRIVER_VERSION);
  return info;
}

std::vector<DeviceEntry> enumerate_devices() {
  // One thread at a time: the ICD loader and PoCL initialise their platforms and devices on the
  // first calls, and a thread that asks while another initialises sees none (backends created on
  // 8 threads at once failed with "no OpenCL platform found", or crashed).
  static std::mutex lock;
  std::lock_guard<std::mutex> guard(lock);
  std::vector<DeviceEntry> out;
  for (cl_platform_id p : platforms()) {
    for (cl_device_id d : devices(p)) {
      out.push_back({p, d, describe_device(d, static_cast<int>(out.size()))});
    }
  }
  return out;
}

DeviceEntry select_device(const std::string& spec) {
  const auto all = enumerate_devices();
  if (all.empty()) {
    const char* vendors = std::getenv("OCL_ICD_VENDORS");
    throw BackendLoadError(
        "no OpenCL platform found: the ICD loader lists no platform with a device" +
        std::string(vendors ? " (OCL_ICD_VENDORS=" + std::string(vendors) + ")" : "") +
        "; install an OpenCL driver (e.g. Debian's pocl-opencl-icd) or use CRBM_BACKEND=cpu");
  }
  std::vector<std::string> parts;
  {
    std::stringstream in(spec);
    std::string part;
    while (std::getline(in, part, ':')) parts.push_back(part);
    if (!spec.empty() && spec.back() == ':') parts.emplace_back();
  }
  if (parts.size() > 3) {
    throw BackendLoadError(
        "the device choice '" + spec +
        "' (BackendOptions::device, CRBM_OPENCL_DEVICE) has more than 3 parts; the form is "
        "<platform substring>:<CPU|GPU|ACCELERATOR|ALL>:<index or name>");
  }
  parts.resize(3);
  const std::string& platform = parts[0];
  const std::string kind = lower(parts[1]);
  const std::string& which = parts[2];
  if (!kind.empty() && kind != "cpu" && kind != "gpu" && kind != "accelerator" && kind != "all") {
    throw BackendLoadError("the device choice '" + spec + "' (CRBM_OPENCL_DEVICE): device type '" +
                           parts[1] + "' is not one of CPU, GPU, ACCELERATOR, ALL");
  }
  std::vector<DeviceEntry> matching;
  for (const auto& e : all) {
    if (!platform.empty() && !contains(e.info.platform, platform)) continue;
    if (!kind.empty() && kind != "all" && lower(e.info.kind) != kind) continue;
    matching.push_back(e);
  }
  if (!which.empty()) {
    const bool numeric =
        std::all_of(which.begin(), which.end(), [](unsigned char c) { return std::isdigit(c); });
    std::vector<DeviceEntry> chosen;
    if (numeric) {
      const std::size_t i = std::stoul(which);
      if (i < matching.size()) chosen.push_back(matching[i]);
    } else {
      for (const auto& e : matching) {
        if (contains(e.info.name, which)) chosen.push_back(e);
      }
    }
    matching = chosen;
  }
  if (matching.empty()) {
    throw BackendLoadError("no OpenCL device matches the device choice '" + spec +
                           "' (BackendOptions::device, CRBM_OPENCL_DEVICE; form <platform "
                           "substring>:<CPU|GPU|ACCELERATOR|ALL>:<index or "
                           "name>); devices found:" +
                           listing(all));
  }
  std::stable_sort(matching.begin(), matching.end(),
                   [](const DeviceEntry& a, const DeviceEntry& b) {
                     const int ra = kind_rank(a.info.kind), rb = kind_rank(b.info.kind);
                     if (ra != rb) return ra < rb;
                     return a.info.compute_units > b.info.compute_units;
                   });
  log(LogLevel::kDebug, "OpenCL device chosen: ", matching.front().info.platform, " / ",
      matching.front().info.name);
  return matching.front();
}

}  // namespace crbm::opencl
