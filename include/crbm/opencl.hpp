// The OpenCL backend's extras for host applications that have their own OpenCL context
// (include this only where you include <CL/cl.h>; libcrbm itself never links OpenCL).
//
// Everything here is reached through the registry by name (the plugin is loaded at run time):
//   crbm::opencl_interop() returns the functions, or throws BackendLoadError.
//
// Ordering: every crbm operation on an OpenCL backend is enqueued, in order, on the backend's one
// in-order command queue. A host that enqueues its own kernels on that same queue (queue())
// gets them ordered with crbm's work for free. A host that uses another queue orders the two
// with events: wait_for(backend, events) makes crbm's later work wait for the host's events, and
// marker(backend) returns an event that completes when everything crbm enqueued so far has.
#pragma once

#include <CL/cl.h>

#include <memory>

#include "crbm/backend.hpp"
#include "crbm/error.hpp"
#include "crbm/registry.hpp"

namespace crbm {

struct OpenclInterop {
  // ABI: create_from_handles stays the first member (the C API reads it without OpenCL headers).
  /// A backend on the host's context, device and in-order queue (retained; released when the
  /// backend is destroyed). No second context is created.
  Backend* (*create_from_handles)(cl_context, cl_device_id, cl_command_queue);
  /// A rows x cols float32 (or int32) tensor over the host's buffer, starting `offset` elements
  /// in; no copy. The buffer is retained while the tensor (or a view of it) lives, and must belong
  /// to the backend's context and be large enough (InvalidArgument otherwise).
  Tensor (*wrap_buffer)(Backend& backend, cl_mem buffer, std::size_t offset, std::int64_t rows,
                        std::int64_t cols, DType dtype);
  /// The cl_mem behind a tensor of an OpenCL backend, and the tensor's offset in elements.
  cl_mem (*buffer_of)(const Tensor& tensor);
  /// The backend's context, device and queue.
  cl_context (*context)(Backend& backend);
  cl_device_id (*device)(Backend& backend);
  cl_command_queue (*queue)(Backend& backend);
  /// crbm's next operations wait for these host events (a barrier on crbm's queue).
  void (*wait_for)(Backend& backend, cl_uint count, const cl_event* events);
  /// An event that completes when all work crbm has enqueued so far has; release it yourself.
  cl_event (*marker)(Backend& backend);
  /// Empties CLBlast's process-wide program cache, which holds a reference to every context it
  /// compiled for; call after destroying the last backend on a context you want freed.
  void (*release_gemm_cache)();
  /// create_from_handles with options for the GEMM choice, the CLBlast tuning and the kernel
  /// cache (create_from_handles uses the defaults: no disk cache).
  Backend* (*create_from_handles_with)(cl_context, cl_device_id, cl_command_queue,
                                       const BackendOptions& options);
};

/// The OpenCL backend's interop functions (loads the plugin if needed, from the search path that
/// CRBM_BACKEND_PATH begins, as create_backend_from_env does).
inline const OpenclInterop& opencl_interop() {
  static const OpenclInterop* table = [] {
    auto* t = reinterpret_cast<const OpenclInterop*>(
        Registry::instance().get_proc_address("opencl", "crbm_opencl_interop",
                                              BackendOptions::from_env()));  // CRBM_BACKEND_PATH
    if (!t) throw BackendLoadError("the OpenCL plugin has no interop table (crbm_opencl_interop)");
    return t;
  }();
  return *table;
}

}  // namespace crbm
