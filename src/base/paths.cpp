#include "crbm/paths.hpp"

#include <cstdlib>

namespace crbm {

std::string shared_data_dir() {
  if (const char* env = std::getenv("CRBM_DATA_DIR"); env && *env) return env;
  return CRBM_SOURCE_DATA_DIR;
}

}  // namespace crbm
