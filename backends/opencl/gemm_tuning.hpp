// CLBlast's GEMM parameters for devices whose defaults CLBlast's database gets badly wrong,
// measured with bench/tune_clblast.sh and applied with clblast::OverrideParameters before the
// backend's first product. CRBM_CLBLAST_TUNING=0 leaves CLBlast's own choice (e.g. for a host
// application that tunes CLBlast itself: the override holds for every CLBlast user of the device
// in the process).
#pragma once

#include <string>

#include "cl_common.hpp"

namespace crbm::opencl {

/// Applies the stored parameters that match `device`, if any; returns a one-line description of
/// what was applied ("" when nothing was). Throws DeviceError if CLBlast refuses them.
std::string apply_gemm_tuning(cl_device_id device);

}  // namespace crbm::opencl
