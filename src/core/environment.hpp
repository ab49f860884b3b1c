// The environment variables that choose and set up a backend, read in one place
// (environment.cpp): the registry and the backends themselves read none.
#pragma once

#include <string>

namespace crbm {

/// CRBM_BACKEND as set (empty when unset).
std::string backend_name_from_env();

}  // namespace crbm
