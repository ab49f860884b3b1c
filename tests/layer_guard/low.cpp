// The lower layer: may use nothing above it.
#include "crbm/low.hpp"

#ifdef LOW_INCLUDES_HIGH
#include "crbm/high.hpp"  // not visible to this layer: a compile error
#endif

namespace crbm {

#ifdef LOW_CALLS_HIGH
int high_value();  // a forward declaration hiding a call up the order: the link-time check
#endif

int low_value() {
#if defined(LOW_INCLUDES_HIGH) || defined(LOW_CALLS_HIGH)
  return 1 + high_value();
#else
  return 1;
#endif
}

}  // namespace crbm
