#include "gemm_tuning.hpp"

#include <clblast.h>

#include <cstdlib>
#include <mutex>
#include <unordered_map>

#include "crbm/error.hpp"
#include "device_select.hpp"

namespace crbm::opencl {
namespace {

struct Tuning {
  const char* platform;  // substring of the platform name
  cl_device_type type;
  const char* kernel;  // CLBlast kernel family
  std::unordered_map<std::string, std::size_t> parameters;
  const char* measured;  // where, on what, with what gain
};

// XgemmDirect is what CLBlast runs at this library's shapes (below its 896^3 indirect limit).
// PoCL on the CPU: CLBlast's defaults (WGD 16, 8x8 threads, no vectors) reach 12 GFLOP/s at the
// model's products; 4x4 threads of 8x8 vector tiles, without local-memory padding, reach 26-32
// (NN 100x600x744: 11.4 -> 34.7, NT 100x200x600: 10.0 -> 20.8, TN 744x600x100: 10.5 -> 54.7
// GFLOP/s in one run of bench/tune_clblast.sh; with padding 21-26).
const Tuning kTunings[] = {
    {"Portable Computing Language",
     CL_DEVICE_TYPE_CPU,
     "XgemmDirect",
     {{"WGD", 32},
      {"MDIMCD", 4},
      {"NDIMCD", 4},
      {"MDIMAD", 4},
      {"NDIMBD", 4},
      {"KWID", 2},
      {"VWMD", 8},
      {"VWND", 8},
      {"PADA", 0},
      {"PADB", 0}},
     "measured with PoCL 3.1 on a 2-core AMD EPYC, skylake-avx512 target, 2026-12-15"},
};

}  // namespace

std::string prepare_clblast(cl_device_id device, bool apply_tuning) {
  static std::mutex lock;
  static bool table_filled = false;
  std::lock_guard<std::mutex> guard(lock);
  if (!table_filled) {
    // Any lookup fills CLBlast's static table; the parameters themselves are not needed.
    std::unordered_map<std::string, std::size_t> parameters;
    const auto status =
        clblast::RetrieveParameters(device, "XgemmDirect", clblast::Precision::kSingle, parameters);
    if (status != clblast::StatusCode::kSuccess) {
      throw DeviceError("CLBlast could not read its parameters for this device (status " +
                            std::to_string(static_cast<int>(status)) + ")",
                        static_cast<int>(status), "clblast::RetrieveParameters",
                        std::string(__FILE__) + ":" + std::to_string(__LINE__));
    }
    table_filled = true;
  }
  if (!apply_tuning) return "";
  const DeviceInfo info = describe_device(device, 0);
  cl_device_type type = 0;
  clGetDeviceInfo(device, CL_DEVICE_TYPE, sizeof type, &type, nullptr);
  for (const Tuning& t : kTunings) {
    if (info.platform.find(t.platform) == std::string::npos || !(type & t.type)) continue;
    const auto status =
        clblast::OverrideParameters(device, t.kernel, clblast::Precision::kSingle, t.parameters);
    if (status != clblast::StatusCode::kSuccess) {
      throw DeviceError(
          "CLBlast refused the stored " + std::string(t.kernel) + " parameters (status " +
              std::to_string(static_cast<int>(status)) +
              "); BackendOptions::clblast_tuning = false (CRBM_CLBLAST_TUNING=0) skips them",
          static_cast<int>(status), "clblast::OverrideParameters",
          std::string(__FILE__) + ":" + std::to_string(__LINE__));
    }
    return std::string(t.kernel) + " parameters for " + t.platform + " (" + t.measured + ")";
  }
  return "";
}

}  // namespace crbm::opencl
