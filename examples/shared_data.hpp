// Where the examples and the tests find the shared motion data (never part of this repository):
// CRBM_DATA_DIR if set, else the folder the build was configured with, ../shared/data beside
// the source tree (CRBM_SOURCE_DATA_DIR, defined by examples/ and tests/). Not part of libcrbm.
// The folder may not exist: callers skip their real-data work then.
#pragma once

#include <cstdlib>
#include <string>

namespace crbm {

inline std::string shared_data_dir() {
  const char* dir = std::getenv("CRBM_DATA_DIR");
  return dir && *dir ? std::string(dir) : std::string(CRBM_SOURCE_DATA_DIR);
}

}  // namespace crbm
