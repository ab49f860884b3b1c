// OpenCL headers at the version crbm targets, and turning OpenCL status codes into DeviceError.
#pragma once

#ifndef CL_TARGET_OPENCL_VERSION
#define CL_TARGET_OPENCL_VERSION 120
#endif
#include <CL/cl.h>

#include <string>
#include <vector>

namespace crbm::opencl {

/// Name of an OpenCL status code ("CL_OUT_OF_RESOURCES").
const char* error_name(cl_int code);

/// Throws DeviceError naming the call, the code and where in crbm it was made.
[[noreturn]] void throw_device_error(cl_int code, const char* call, const char* file, int line);

/// A string-valued property of a device / platform.
std::string device_string(cl_device_id device, cl_device_info what);
std::string platform_string(cl_platform_id platform, cl_platform_info what);

/// All platforms; empty (not an error) where the ICD loader finds none.
std::vector<cl_platform_id> platforms();
/// All devices of a platform; empty where it has none.
std::vector<cl_device_id> devices(cl_platform_id platform);

}  // namespace crbm::opencl

#define CRBM_CL_CHECK(call)                                                           \
  do {                                                                                \
    const cl_int crbm_cl_status_ = (call);                                            \
    if (crbm_cl_status_ != CL_SUCCESS)                                                \
      ::crbm::opencl::throw_device_error(crbm_cl_status_, #call, __FILE__, __LINE__); \
  } while (0)
