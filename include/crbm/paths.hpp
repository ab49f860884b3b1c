// Where crbm finds the shared motion data used by its tests, examples and benchmarks.
#pragma once

#include <string>

#include "crbm/export.hpp"

namespace crbm {

/// CRBM_DATA_DIR if set, else the `shared/data` folder beside the source tree this library was
/// built from (../shared/data from the project root). The folder may not exist.
CRBM_API std::string shared_data_dir();

}  // namespace crbm
