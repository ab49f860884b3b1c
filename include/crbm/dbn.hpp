// Deprecated since crbm 0.2: the header of ConditionalDbn is crbm/conditional_dbn.hpp (or the
// umbrella crbm/crbm.hpp). This forwarding header goes in crbm 0.3.
#pragma once

#pragma message( \
    "crbm/dbn.hpp is deprecated and goes in crbm 0.3: include crbm/conditional_dbn.hpp or crbm/crbm.hpp")
#include "crbm/conditional_dbn.hpp"
