// Deprecated since crbm 0.2: the header of FactoredConditionalRbm is
// crbm/factored_conditional_rbm.hpp (or the umbrella crbm/crbm.hpp). This forwarding header goes in
// crbm 0.3.
#pragma once

#pragma message( \
    "crbm/fcrbm.hpp is deprecated and goes in crbm 0.3: include crbm/factored_conditional_rbm.hpp or crbm/crbm.hpp")
#include "crbm/factored_conditional_rbm.hpp"
