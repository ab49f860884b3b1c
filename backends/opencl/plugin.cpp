// Entry point of the OpenCL backend plugin (libcrbm-backend-opencl.so).
#include "crbm/impl/plugin.hpp"

#include <clblast.h>

#include <cstdlib>
#include <cstring>

#include "crbm/error.hpp"
#include "crbm/opencl.hpp"
#include "device_select.hpp"
#include "opencl_backend.hpp"

namespace crbm::opencl {
namespace {

std::vector<DeviceInfo> list_devices() {
  std::vector<DeviceInfo> out;
  for (auto& e : enumerate_devices()) out.push_back(e.info);
  if (out.empty()) select_device("");  // throws the "no OpenCL platform" explanation
  return out;
}

std::unique_ptr<Backend> create(const BackendOptions& options) {
  return std::make_unique<Backend>(
      "opencl", std::make_unique<OpenclBackend>(select_device(options.device).device, options));
}

/// Creates a backend on a host application's own OpenCL context, device and in-order queue.
Backend* create_from_handles(cl_context context, cl_device_id device, cl_command_queue queue) {
  return new Backend("opencl", std::make_unique<OpenclBackend>(context, device, queue));
}

Backend* create_from_handles_with(cl_context context, cl_device_id device, cl_command_queue queue,
                                  const BackendOptions& options) {
  return new Backend("opencl", std::make_unique<OpenclBackend>(context, device, queue, options));
}

/// CLBlast caches its compiled GEMM programs per context, process-wide, and those programs hold a
/// reference to their context. A host that destroys its context and wants it freed calls this
/// after destroying every crbm backend on it (later GEMMs compile again).
void release_gemm_cache() { clblast::ClearCache(); }

OpenclBackend& as_opencl(Backend& be) {
  auto* o = dynamic_cast<OpenclBackend*>(&be.implementation());
  if (!o) throw InvalidArgument("the " + be.name() + " backend is not an OpenCL backend");
  return *o;
}

const OpenclInterop kInterop = {
    &create_from_handles,
    [](Backend& be, cl_mem buffer, std::size_t offset, std::int64_t rows, std::int64_t cols,
       DType dtype) { return as_opencl(be).wrap(buffer, offset, rows, cols, dtype); },
    [](const Tensor& t) -> cl_mem {
      if (!t.backend() || t.backend()->name() != "opencl")
        throw InvalidArgument("buffer_of: not an OpenCL tensor");
      return OpenclBackend::buffer_of(t);
    },
    [](Backend& be) { return as_opencl(be).context(); },
    [](Backend& be) { return as_opencl(be).device_id(); },
    [](Backend& be) { return as_opencl(be).queue(); },
    [](Backend& be, cl_uint n, const cl_event* events) { as_opencl(be).wait_for(n, events); },
    [](Backend& be) { return as_opencl(be).marker(); },
    &release_gemm_cache,
    &create_from_handles_with,
};

void* plugin_proc(const char* name) {
  if (std::strcmp(name, "crbm_opencl_interop") == 0) {
    return const_cast<void*>(static_cast<const void*>(&kInterop));
  }
  if (std::strcmp(name, "crbm_opencl_create_from_handles") == 0) {
    return reinterpret_cast<void*>(&create_from_handles);
  }
  if (std::strcmp(name, "crbm_opencl_create_from_handles_with") == 0) {
    return reinterpret_cast<void*>(&create_from_handles_with);
  }
  if (std::strcmp(name, "crbm_opencl_release_gemm_cache") == 0) {
    return reinterpret_cast<void*>(&release_gemm_cache);
  }
  return nullptr;
}

const PluginInterface kInterface = {
    kPluginAbiVersion, "opencl", "OpenCL devices: CLBlast GEMM and crbm kernels",
    &list_devices,     &create,  &plugin_proc,
};

}  // namespace
}  // namespace crbm::opencl

extern "C" __attribute__((visibility("default"))) const crbm::PluginInterface*
crbm_backend_plugin() {
  return &crbm::opencl::kInterface;
}
