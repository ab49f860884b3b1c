// Times CLBlast's direct GEMM kernel (XgemmDirect, what CLBlast runs at crbm's shapes) with one
// set of parameters on the first OpenCL device, at the three products of an FCRBM CD step:
//   tune_clblast                       CLBlast's own parameters for the device
//   tune_clblast WGD MDIMCD NDIMCD MDIMAD NDIMBD KWID VWMD VWND PADA PADB
// Prints GFLOP/s per product and their harmonic mean, or "wrong" when the result is not A*B.
// bench/tune_clblast.sh runs it over a list of candidates (each in its own process, with a
// time limit: some parameter sets take minutes to compile). The winner goes into
// backends/opencl/gemm_tuning.cpp.
#define CL_TARGET_OPENCL_VERSION 120
#define CL_USE_DEPRECATED_OPENCL_1_2_APIS
#include <CL/cl.h>
#include <clblast.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unordered_map>
#include <vector>

namespace {

cl_context context;
cl_command_queue queue;

// GFLOP/s of C = op(A) op(B) (row-major, all ones times 0.5), or -1 if the result is wrong.
double time_gemm(std::size_t m, std::size_t n, std::size_t k, clblast::Transpose ta,
                 clblast::Transpose tb) {
  using clblast::Transpose;
  const std::vector<float> half(std::max({m * k, k * n, m * n}), 0.5f);
  cl_int err = CL_SUCCESS;
  cl_mem a = clCreateBuffer(context, CL_MEM_READ_WRITE, m * k * 4, nullptr, &err);
  cl_mem b = clCreateBuffer(context, CL_MEM_READ_WRITE, k * n * 4, nullptr, &err);
  cl_mem c = clCreateBuffer(context, CL_MEM_READ_WRITE, m * n * 4, nullptr, &err);
  clEnqueueWriteBuffer(queue, a, CL_TRUE, 0, m * k * 4, half.data(), 0, nullptr, nullptr);
  clEnqueueWriteBuffer(queue, b, CL_TRUE, 0, k * n * 4, half.data(), 0, nullptr, nullptr);
  const std::size_t lda = ta == Transpose::kYes ? m : k, ldb = tb == Transpose::kYes ? k : n;
  bool ok = true;
  const auto run = [&] {
    ok = ok &&
         clblast::Gemm<float>(clblast::Layout::kRowMajor, ta, tb, m, n, k, 1.0f, a, 0, lda, b, 0,
                              ldb, 0.0f, c, 0, n, &queue, nullptr) == clblast::StatusCode::kSuccess;
  };
  run();  // compiles
  std::vector<float> out(m * n);
  clEnqueueReadBuffer(queue, c, CL_TRUE, 0, m * n * 4, out.data(), 0, nullptr, nullptr);
  for (float v : out) ok = ok && std::fabs(v - 0.25f * float(k)) <= 1e-3f * float(k);
  constexpr int kReps = 8;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kReps && ok; ++i) run();
  clFinish(queue);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / kReps;
  for (cl_mem x : {a, b, c}) clReleaseMemObject(x);
  return ok ? 2.0 * double(m) * double(n) * double(k) / seconds * 1e-9 : -1.0;
}

}  // namespace

int main(int argc, char** argv) {
  cl_platform_id platform = nullptr;
  cl_device_id device = nullptr;
  if (clGetPlatformIDs(1, &platform, nullptr) != CL_SUCCESS ||
      clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 1, &device, nullptr) != CL_SUCCESS) {
    std::fprintf(stderr, "tune_clblast: no OpenCL device\n");
    return 2;
  }
  cl_int err = CL_SUCCESS;
  context = clCreateContext(nullptr, 1, &device, nullptr, nullptr, &err);
  queue = clCreateCommandQueue(context, device, 0, &err);
  const char* names[] = {"WGD",  "MDIMCD", "NDIMCD", "MDIMAD", "NDIMBD",
                         "KWID", "VWMD",   "VWND",   "PADA",   "PADB"};
  std::string label = "CLBlast's own";
  if (argc == 11) {
    std::unordered_map<std::string, std::size_t> p;
    label.clear();
    for (int i = 0; i < 10; ++i) {
      p[names[i]] = std::strtoul(argv[i + 1], nullptr, 10);
      label += std::string(names[i]) + "=" + argv[i + 1] + " ";
    }
    if (clblast::OverrideParameters(device, "XgemmDirect", clblast::Precision::kSingle, p) !=
        clblast::StatusCode::kSuccess) {
      std::printf("%s: refused by CLBlast\n", label.c_str());
      return 1;
    }
  } else if (argc != 1) {
    std::fprintf(
        stderr, "usage: tune_clblast [WGD MDIMCD NDIMCD MDIMAD NDIMBD KWID VWMD VWND PADA PADB]\n");
    return 2;
  }
  using clblast::Transpose;
  const double nn = time_gemm(100, 600, 744, Transpose::kNo, Transpose::kNo);   // hidden input
  const double nt = time_gemm(100, 200, 600, Transpose::kNo, Transpose::kYes);  // factor messages
  const double tn = time_gemm(744, 600, 100, Transpose::kYes, Transpose::kNo);  // statistics
  if (nn < 0 || nt < 0 || tn < 0) {
    std::printf("%s: wrong result\n", label.c_str());
    return 1;
  }
  std::printf(
      "%s: NN 100x600x744 %.1f, NT 100x200x600 %.1f, TN 744x600x100 %.1f GFLOP/s, harmonic mean "
      "%.1f\n",
      label.c_str(), nn, nt, tn, 3.0 / (1.0 / nn + 1.0 / nt + 1.0 / tn));
  return 0;
}
