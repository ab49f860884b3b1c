# A small project that uses crbm's layer guard (cmake/Layers.cmake) on two layers, built by the
# tests core.layer_guard.* with -DVIOLATION=none|include|call: the guard must pass the first,
# and stop the build when the lower layer includes the upper one's header (a compile error) or
# calls it through a forward declaration of its own (the link-time check).
cmake_minimum_required(VERSION 3.25)
project(layer_guard LANGUAGES CXX)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(VIOLATION none CACHE STRING "none, include (the low layer includes a high header) or call (a forward declaration)")
set(CRBM_LAYER_HEADER_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/include)
include(${CRBM_SOURCE_DIR}/cmake/Layers.cmake)
set(low_definitions "")
if(VIOLATION STREQUAL "include")
  set(low_definitions LOW_INCLUDES_HIGH)
elseif(VIOLATION STREQUAL "call")
  set(low_definitions LOW_CALLS_HIGH)
endif()
crbm_layer(low HEADERS crbm/low.hpp SOURCES low.cpp)
crbm_layer(high USES low HEADERS crbm/high.hpp SOURCES high.cpp)
target_compile_definitions(crbm_low PRIVATE ${low_definitions})
crbm_check_layer_headers(${CMAKE_CURRENT_SOURCE_DIR}/include)
add_library(two_layers SHARED $<TARGET_OBJECTS:crbm_low> $<TARGET_OBJECTS:crbm_high>)
crbm_check_layers(two_layers low high)
