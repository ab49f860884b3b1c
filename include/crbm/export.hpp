// Symbol visibility for the public API of libcrbm.
#pragma once

#if defined(CRBM_BUILDING_LIBRARY)
#define CRBM_API __attribute__((visibility("default")))
#else
#define CRBM_API __attribute__((visibility("default")))
#endif
