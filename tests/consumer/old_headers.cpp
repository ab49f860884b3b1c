// The header names of crbm 0.1 still compile (with a deprecation note) in crbm 0.2.
#include <crbm/dbn.hpp>
#include <crbm/fcrbm.hpp>

bool old_headers_declare_their_classes() {
  return sizeof(crbm::ConditionalDbn) > 0 && sizeof(crbm::FactoredConditionalRbm) > 0;
}
