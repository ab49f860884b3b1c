# A small project that uses crbm's Eigen guard (cmake/EigenUnits.cmake) on two Eigen units, built
# by the tests core.eigen_guard.* with -DMISMATCH=none|align|isa: the guard must pass the first
# and stop the build of the other two, naming both units.
cmake_minimum_required(VERSION 3.25)
project(eigen_guard LANGUAGES CXX)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(MISMATCH none CACHE STRING "none, align (EIGEN_MAX_ALIGN_BYTES on one unit) or isa (-m flags)")
set(CRBM_ISA_OPTIONS "")
include(${CRBM_SOURCE_DIR}/cmake/EigenUnits.cmake)
add_library(two_units SHARED first_unit.cpp second_unit.cpp)
crbm_use_eigen(two_units)
if(MISMATCH STREQUAL "align")
  set_source_files_properties(second_unit.cpp PROPERTIES COMPILE_DEFINITIONS EIGEN_MAX_ALIGN_BYTES=16)
elseif(MISMATCH STREQUAL "isa")
  set_source_files_properties(second_unit.cpp PROPERTIES COMPILE_OPTIONS -mavx2)
endif()
