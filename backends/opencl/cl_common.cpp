#include "cl_common.hpp"

#include "crbm/error.hpp"

namespace crbm::opencl {

const char* error_name(cl_int code) {
  switch (code) {
#define CRBM_CL_ERR(name) \
  case name:              \
    return #name;
    CRBM_CL_ERR(CL_SUCCESS)
    CRBM_CL_ERR(CL_DEVICE_NOT_FOUND)
    CRBM_CL_ERR(CL_DEVICE_NOT_AVAILABLE)
    CRBM_CL_ERR(CL_COMPILER_NOT_AVAILABLE)
    CRBM_CL_ERR(CL_MEM_OBJECT_ALLOCATION_FAILURE)
    CRBM_CL_ERR(CL_OUT_OF_RESOURCES)
    CRBM_CL_ERR(CL_OUT_OF_HOST_MEMORY)
    CRBM_CL_ERR(CL_PROFILING_INFO_NOT_AVAILABLE)
    CRBM_CL_ERR(CL_MEM_COPY_OVERLAP)
    CRBM_CL_ERR(CL_IMAGE_FORMAT_MISMATCH)
    CRBM_CL_ERR(CL_IMAGE_FORMAT_NOT_SUPPORTED)
    CRBM_CL_ERR(CL_BUILD_PROGRAM_FAILURE)
    CRBM_CL_ERR(CL_MAP_FAILURE)
    CRBM_CL_ERR(CL_MISALIGNED_SUB_BUFFER_OFFSET)
    CRBM_CL_ERR(CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST)
    CRBM_CL_ERR(CL_COMPILE_PROGRAM_FAILURE)
    CRBM_CL_ERR(CL_LINKER_NOT_AVAILABLE)
    CRBM_CL_ERR(CL_LINK_PROGRAM_FAILURE)
    CRBM_CL_ERR(CL_DEVICE_PARTITION_FAILED)
    CRBM_CL_ERR(CL_KERNEL_ARG_INFO_NOT_AVAILABLE)
    CRBM_CL_ERR(CL_INVALID_VALUE)
    CRBM_CL_ERR(CL_INVALID_DEVICE_TYPE)
    CRBM_CL_ERR(CL_INVALID_PLATFORM)
    CRBM_CL_ERR(CL_INVALID_DEVICE)
    CRBM_CL_ERR(CL_INVALID_CONTEXT)
    CRBM_CL_ERR(CL_INVALID_QUEUE_PROPERTIES)
    CRBM_CL_ERR(CL_INVALID_COMMAND_QUEUE)
    CRBM_CL_ERR(CL_INVALID_HOST_PTR)
    CRBM_CL_ERR(CL_INVALID_MEM_OBJECT)
    CRBM_CL_ERR(CL_INVALID_BINARY)
    CRBM_CL_ERR(CL_INVALID_BUILD_OPTIONS)
    CRBM_CL_ERR(CL_INVALID_PROGRAM)
    CRBM_CL_ERR(CL_INVALID_PROGRAM_EXECUTABLE)
    CRBM_CL_ERR(CL_INVALID_KERNEL_NAME)
    CRBM_CL_ERR(CL_INVALID_KERNEL_DEFINITION)
    CRBM_CL_ERR(CL_INVALID_KERNEL)
    CRBM_CL_ERR(CL_INVALID_ARG_INDEX)
    CRBM_CL_ERR(CL_INVALID_ARG_VALUE)
    CRBM_CL_ERR(CL_INVALID_ARG_SIZE)
    CRBM_CL_ERR(CL_INVALID_KERNEL_ARGS)
    CRBM_CL_ERR(CL_INVALID_WORK_DIMENSION)
    CRBM_CL_ERR(CL_INVALID_WORK_GROUP_SIZE)
    CRBM_CL_ERR(CL_INVALID_WORK_ITEM_SIZE)
    CRBM_CL_ERR(CL_INVALID_GLOBAL_OFFSET)
    CRBM_CL_ERR(CL_INVALID_EVENT_WAIT_LIST)
    CRBM_CL_ERR(CL_INVALID_EVENT)
    CRBM_CL_ERR(CL_INVALID_OPERATION)
    CRBM_CL_ERR(CL_INVALID_BUFFER_SIZE)
    CRBM_CL_ERR(CL_INVALID_GLOBAL_WORK_SIZE)
    CRBM_CL_ERR(CL_INVALID_PROPERTY)
#undef CRBM_CL_ERR
    case -1001:
      return "CL_PLATFORM_NOT_FOUND_KHR";
    default:
      return "unknown OpenCL error";
  }
}

void throw_device_error(cl_int code, const char* call, const char* file, int line) {
  std::string where = std::string(file) + ":" + std::to_string(line);
  std::string call_name = call;
  if (auto paren = call_name.find('('); paren != std::string::npos) call_name.resize(paren);
  throw DeviceError("OpenCL call " + call_name + " failed with " + error_name(code) + " (" +
                        std::to_string(code) + ") at " + where,
                    code, call_name, where);
}

std::string device_string(cl_device_id device, cl_device_info what) {
  size_t size = 0;
  if (clGetDeviceInfo(device, what, 0, nullptr, &size) != CL_SUCCESS || size == 0) return {};
  std::string s(size, '\0');
  clGetDeviceInfo(device, what, size, s.data(), nullptr);
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return s;
}

std::string platform_string(cl_platform_id platform, cl_platform_info what) {
  size_t size = 0;
  if (clGetPlatformInfo(platform, what, 0, nullptr, &size) != CL_SUCCESS || size == 0) return {};
  std::string s(size, '\0');
  clGetPlatformInfo(platform, what, size, s.data(), nullptr);
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return s;
}

std::vector<cl_platform_id> platforms() {
  cl_uint count = 0;
  const cl_int status = clGetPlatformIDs(0, nullptr, &count);
  if (status == -1001 /* CL_PLATFORM_NOT_FOUND_KHR */ || count == 0) return {};
  CRBM_CL_CHECK(status);
  std::vector<cl_platform_id> ids(count);
  CRBM_CL_CHECK(clGetPlatformIDs(count, ids.data(), nullptr));
  return ids;
}

std::vector<cl_device_id> devices(cl_platform_id platform) {
  cl_uint count = 0;
  const cl_int status = clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 0, nullptr, &count);
  if (status == CL_DEVICE_NOT_FOUND || count == 0) return {};
  CRBM_CL_CHECK(status);
  std::vector<cl_device_id> ids(count);
  CRBM_CL_CHECK(clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, count, ids.data(), nullptr));
  return ids;
}

}  // namespace crbm::opencl
