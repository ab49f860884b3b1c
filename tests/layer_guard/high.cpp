// The upper layer: uses the lower one.
#include "crbm/high.hpp"

#include "crbm/low.hpp"

namespace crbm {

int high_value() { return 1 + low_value(); }

}  // namespace crbm
