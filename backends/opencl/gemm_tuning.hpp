// CLBlast's GEMM parameters for devices whose defaults CLBlast's database gets badly wrong,
// measured with bench/tune_clblast.sh and applied with clblast::OverrideParameters before the
// backend's first product. CRBM_CLBLAST_TUNING=0 leaves CLBlast's own choice (e.g. for a host
// application that tunes CLBlast itself: the override holds for every CLBlast user of the device
// in the process).
#pragma once

#include <string>

#include "cl_common.hpp"

namespace crbm::opencl {

/// Readies CLBlast for `device` before the backend's first product, and with `apply_tuning`
/// applies the stored parameters that match it, if any. Returns a one-line description of what
/// was applied ("" when nothing was). Throws DeviceError if CLBlast refuses them.
///
/// Safe to call from many threads at once. CLBlast 1.5 fills its parameter table on the first
/// lookup in the process without a lock, and two backends made at the same time in two threads
/// raced there (ThreadSanitizer, tests/long_run.c threads). The first call here makes that
/// lookup under a process-wide lock, so every later CLBlast call only reads the table. A host
/// application that calls CLBlast in other threads while a backend is being made is not covered.
std::string prepare_clblast(cl_device_id device, bool apply_tuning);

}  // namespace crbm::opencl
