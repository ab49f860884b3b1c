// OpenCL-only behaviour: the on-disk kernel cache (written, verified, rebuilt when damaged) and a
// backend made from a host application's own context, device and queue.
#include <CL/cl.h>
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "crbm/error.hpp"
#include "crbm/instrumentation.hpp"
#include "crbm/opencl.hpp"
#include "crbm/registry.hpp"
#include "harness.hpp"
#include "program_cache.hpp"

namespace fs = std::filesystem;

namespace {

std::vector<fs::path> cache_entries(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".clbin") out.push_back(e.path());
  }
  return out;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A quick check that a backend computes: 2x2 GEMM and a uniform draw.
void check_backend_works(crbm::Backend& be) {
  crbm::Tensor a = crbm::test::make_tensor(be, 2, 2, {1, 2, 3, 4});
  crbm::Tensor c = be.alloc(2, 2);
  be.gemm(crbm::Transpose::kNo, crbm::Transpose::kNo, 1.0f, a, a, 0.0f, c);
  CHECK(be.download(c) == std::vector<float>{7, 10, 15, 22});
}

}  // namespace

TEST_CASE("the on-disk kernel cache is written, reused and rebuilt when damaged", "[opencl]") {
  if (!crbm::test::backend_or_skip()) return;
  const crbm::test::TempDir tmp("cl-cache");
  const fs::path dir = tmp.path();
  crbm::BackendOptions options;
  options.kernel_cache_dir = tmp.path();
  {
    auto be = crbm::create_backend("opencl", options);
    check_backend_works(*be);
  }
  auto entries = cache_entries(dir);
  REQUIRE(entries.size() == 1);
  const std::string good = read_file(entries[0]);
  CHECK(good.substr(0, 8) == "CRBMCLB1");
  // Damage the binary (flip bytes in the middle); the next backend must notice and rebuild.
  {
    std::string bad = good;
    for (std::size_t i = bad.size() / 2; i < bad.size() / 2 + 64 && i < bad.size(); ++i)
      bad[i] ^= 0x5a;
    std::ofstream(entries[0], std::ios::binary | std::ios::trunc) << bad;
  }
  {
    auto be = crbm::create_backend("opencl", options);
    check_backend_works(*be);
  }
  CHECK(read_file(entries[0]) == good);
  // A truncated entry too.
  fs::resize_file(entries[0], 20);
  {
    auto be = crbm::create_backend("opencl", options);
    check_backend_works(*be);
  }
  CHECK(read_file(entries[0]) == good);
  CHECK(cache_entries(dir).size() == 1);  // no stray temp files
}

TEST_CASE("a backend made from the host's own context, device and queue retains them", "[opencl]") {
  if (!crbm::test::backend_or_skip()) return;
  using Create = crbm::Backend* (*)(cl_context, cl_device_id, cl_command_queue);
  auto create = reinterpret_cast<Create>(
      crbm::Registry::instance().get_proc_address("opencl", "crbm_opencl_create_from_handles"));
  REQUIRE(create != nullptr);
  cl_platform_id platform;
  REQUIRE(clGetPlatformIDs(1, &platform, nullptr) == CL_SUCCESS);
  cl_device_id device;
  REQUIRE(clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 1, &device, nullptr) == CL_SUCCESS);
  cl_int status;
  cl_context context = clCreateContext(nullptr, 1, &device, nullptr, nullptr, &status);
  REQUIRE(status == CL_SUCCESS);
  cl_command_queue queue = clCreateCommandQueue(context, device, 0, &status);
  REQUIRE(status == CL_SUCCESS);
  const auto refs = [&] {
    cl_uint n = 0;
    clGetContextInfo(context, CL_CONTEXT_REFERENCE_COUNT, sizeof n, &n, nullptr);
    return n;
  };
  const cl_uint before = refs();
  {
    std::unique_ptr<crbm::Backend> be(create(context, device, queue));
    CHECK(refs() > before);
    check_backend_works(*be);
  }
  // CLBlast's process-wide program cache still holds the context until it is released.
  auto release = reinterpret_cast<void (*)()>(
      crbm::Registry::instance().get_proc_address("opencl", "crbm_opencl_release_gemm_cache"));
  REQUIRE(release != nullptr);
  release();
  CHECK(refs() == before);
  clReleaseCommandQueue(queue);
  clReleaseContext(context);
}

TEST_CASE("host buffers wrap without a copy, and ordering on one queue and across queues by events",
          "[opencl]") {
  if (!crbm::test::backend_or_skip()) return;
  const crbm::OpenclInterop& cl = crbm::opencl_interop();
  cl_platform_id platform;
  REQUIRE(clGetPlatformIDs(1, &platform, nullptr) == CL_SUCCESS);
  cl_device_id device;
  REQUIRE(clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 1, &device, nullptr) == CL_SUCCESS);
  cl_int st;
  cl_context ctx = clCreateContext(nullptr, 1, &device, nullptr, nullptr, &st);
  cl_command_queue q1 = clCreateCommandQueue(ctx, device, 0, &st);
  cl_command_queue q2 = clCreateCommandQueue(ctx, device, 0, &st);
  const char* src =
      "__kernel void fill(__global float* x, float v, int n) { int i = get_global_id(0); if (i < "
      "n) x[i] = v; }";
  cl_program prog = clCreateProgramWithSource(ctx, 1, &src, nullptr, &st);
  REQUIRE(clBuildProgram(prog, 1, &device, "", nullptr, nullptr) == CL_SUCCESS);
  cl_kernel fill = clCreateKernel(prog, "fill", &st);
  const int n = 1000;
  cl_mem host_in = clCreateBuffer(ctx, CL_MEM_READ_WRITE, n * 4, nullptr, &st);
  cl_mem host_out = clCreateBuffer(ctx, CL_MEM_READ_WRITE, n * 4, nullptr, &st);
  const auto run_fill = [&](cl_command_queue q, cl_mem buf, float v, cl_event* done) {
    clSetKernelArg(fill, 0, sizeof(cl_mem), &buf);
    clSetKernelArg(fill, 1, sizeof(float), &v);
    clSetKernelArg(fill, 2, sizeof(int), &n);
    const size_t global = 1024;
    REQUIRE(clEnqueueNDRangeKernel(q, fill, 1, nullptr, &global, nullptr, 0, nullptr, done) ==
            CL_SUCCESS);
  };
  {
    std::unique_ptr<crbm::Backend> be(cl.create_from_handles(ctx, device, q1));
    const crbm::Tensor in = cl.wrap_buffer(*be, host_in, 0, 10, 100, crbm::DType::kF32);
    const crbm::Tensor out = cl.wrap_buffer(*be, host_out, 100, 9, 100, crbm::DType::kF32);
    CHECK(cl.buffer_of(in) == host_in);
    CHECK(out.offset() == 100);
    CHECK_THROWS_AS(cl.wrap_buffer(*be, host_in, 0, 11, 100, crbm::DType::kF32),
                    crbm::InvalidArgument);
    // 1. Same in-order queue: the host's kernel, then crbm's ops, no synchronisation needed.
    reset_counters(*be);
    run_fill(q1, host_in, 3.0f, nullptr);
    be->copy(in.rows(0, 9), out);
    be->scale(out, 2.0f);
    CHECK(counters(*be).waits == 0);
    std::vector<float> got(900);
    REQUIRE(clEnqueueReadBuffer(q1, host_out, CL_TRUE, 400, 900 * 4, got.data(), 0, nullptr,
                                nullptr) == CL_SUCCESS);
    CHECK(got.front() == 6.0f);
    CHECK(got.back() == 6.0f);
    // 2. Another queue: the host's event gates crbm; crbm's marker gates the host's read.
    cl_event host_done = nullptr;
    run_fill(q2, host_in, 5.0f, &host_done);
    cl.wait_for(*be, 1, &host_done);
    be->copy(in.rows(0, 9), out);
    cl_event crbm_done = cl.marker(*be);
    REQUIRE(clEnqueueReadBuffer(q2, host_out, CL_TRUE, 400, 900 * 4, got.data(), 1, &crbm_done,
                                nullptr) == CL_SUCCESS);
    CHECK(got.front() == 5.0f);
    CHECK(got.back() == 5.0f);
    clReleaseEvent(host_done);
    clReleaseEvent(crbm_done);
    // A buffer of another context is refused.
    cl_context other = clCreateContext(nullptr, 1, &device, nullptr, nullptr, &st);
    cl_mem foreign = clCreateBuffer(other, CL_MEM_READ_WRITE, 16, nullptr, &st);
    CHECK_THROWS_WITH(cl.wrap_buffer(*be, foreign, 0, 1, 4, crbm::DType::kF32),
                      Catch::Contains("another OpenCL context"));
    clReleaseMemObject(foreign);
    clReleaseContext(other);
  }
  // crbm released its references with the tensors. A finished command's own reference is
  // released by the runtime's worker thread shortly after the command completes (PoCL: 3 runs
  // of 300 still saw 2 right after the blocking read), so wait for that, up to 2 s; a reference
  // that crbm kept would stay (an extra clRetainMemObject fails the check).
  clFinish(q1);
  clFinish(q2);
  cl_uint refs = 0;
  for (int waited_ms = 0; waited_ms <= 2000; ++waited_ms) {
    clGetMemObjectInfo(host_in, CL_MEM_REFERENCE_COUNT, sizeof refs, &refs, nullptr);
    if (refs == 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  CHECK(refs == 1);
  clReleaseMemObject(host_in);
  clReleaseMemObject(host_out);
  clReleaseKernel(fill);
  clReleaseProgram(prog);
  clReleaseCommandQueue(q1);
  clReleaseCommandQueue(q2);
  clReleaseContext(ctx);
}

TEST_CASE("a kernel that fails to build is a BuildError with the compiler's log",
          "[opencl][errors]") {
  if (!crbm::test::backend_or_skip()) return;
  cl_platform_id platform = nullptr;
  cl_device_id device = nullptr;
  REQUIRE(clGetPlatformIDs(1, &platform, nullptr) == CL_SUCCESS);
  REQUIRE(clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 1, &device, nullptr) == CL_SUCCESS);
  cl_int err = CL_SUCCESS;
  cl_context context = clCreateContext(nullptr, 1, &device, nullptr, nullptr, &err);
  REQUIRE(err == CL_SUCCESS);
  {
    crbm::opencl::ProgramCache cache(context, device);
    try {
      cache.get("__kernel void broken(__global float* x) { x[0] = undeclared; }", "");
      FAIL("a broken kernel built");
    } catch (const crbm::BuildError& e) {
      CHECK(std::string(e.what()).find("OpenCL kernel build failed") != std::string::npos);
      CHECK(e.log().find("undeclared") != std::string::npos);
    }
    // The cache still builds good programs afterwards.
    CHECK(cache.get("__kernel void fine(__global float* x) { x[0] = 1.0f; }", "") != nullptr);
  }
  clReleaseContext(context);
}
