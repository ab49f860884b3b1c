# crbm: conditional RBMs, factored conditional RBMs and conditional DBNs for human motion.
cmake_minimum_required(VERSION 3.25)
project(crbm VERSION 0.2.0 LANGUAGES C CXX)

# Settings a host project owns when it builds crbm with add_subdirectory: its build type, and
# whether crbm's tests, benchmarks and examples are built (off there by default). The rest of
# what is set here is scoped to crbm's folders.
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(CMakeDependentOption)
option(CRBM_BUILD_OPENCL "Build the OpenCL backend plugin" ON)
option(CRBM_BUILD_CLI "Build the crbm command-line tool (needs CLI11: libcli11-dev)" ON)
# The tests drive the command-line tool: without it they are off.
cmake_dependent_option(CRBM_BUILD_TESTS "Build the Catch2 tests" ${PROJECT_IS_TOP_LEVEL} "CRBM_BUILD_CLI" OFF)
option(CRBM_BUILD_BENCH "Build the benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(CRBM_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
option(CRBM_NATIVE "Compile the library for this machine's vector units (-march=native)" ON)
set(CRBM_PYTHON AUTO CACHE STRING
  "Build the Python module: AUTO (where pybind11, the Python headers and NumPy are found), ON (required) or OFF")
set_property(CACHE CRBM_PYTHON PROPERTY STRINGS AUTO ON OFF)
set(CRBM_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
  "Where `cmake --install` puts the Python package crbm, under the prefix (Debian's layout)")
set(CRBM_SANITIZE "" CACHE STRING "Build everything with these sanitizers (address,undefined | thread)")
option(CRBM_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)

include(GNUInstallDirs)
# Everything lands in two folders so the core library finds its plugin beside itself (dladdr).
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# Warnings on, and no contraction of a*b+c into FMA: the random streams and the reference
# comparisons need the same rounding on every backend (docs/backend.md: random numbers).
set(CRBM_WARNINGS -Wall -Wextra -Wshadow)
add_compile_options(-ffp-contract=off)
if(CRBM_SANITIZE)
  # One flag set for every target (library, plugins, tests), so the plugins' and the tests'
  # allocations are tracked together; a sanitizer report aborts the test that caused it.
  add_compile_options(-fsanitize=${CRBM_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${CRBM_SANITIZE})
  # GCC 12 with a sanitizer warns falsely inside its own headers: the AVX-512 intrinsics'
  # deliberately undefined operands (-Wuninitialized, GCC bug 105593, fixed in 13) and
  # std::function inside <regex> (-Wmaybe-uninitialized). The build without a sanitizer keeps
  # both warnings for our own code.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    add_compile_options(-Wno-uninitialized -Wno-maybe-uninitialized)
  endif()
endif()
if(CRBM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CRBM_FUZZ needs clang (cmake -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# The instruction set of every unit that compiles Eigen (crbm_use_eigen gives these flags to all
# sources of a target, and its guard stops the build when two Eigen units of one binary differ:
# cmake/EigenUnits.cmake says why that crashes). With CRBM_NATIVE, Eigen's elementwise passes and
# the Philox rounds vectorize to the machine's widest units; GCC 12 then warns falsely inside its
# own AVX-512 intrinsics headers (-Wmaybe-uninitialized), so that warning is off in native builds.
set(CRBM_ISA_OPTIONS "")
if(CRBM_NATIVE)
  set(CRBM_ISA_OPTIONS -march=native $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()
include(cmake/EigenUnits.cmake)
find_package(Threads REQUIRED)
set(BLA_VENDOR OpenBLAS)
find_package(BLAS REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(ZLIB REQUIRED)  # zlib1g-dev comes with libmatio-dev; checks MAT files before libmatio
# libxsmm (libxsmm-dev): the CPU backend's JIT kernels for the products of a fixed table
# (backends/cpu/cpu_backend.cpp). AUTO uses it where it is installed.
set(CRBM_XSMM AUTO CACHE STRING "The CPU backend's libxsmm kernels: AUTO (where installed), ON or OFF")
set_property(CACHE CRBM_XSMM PROPERTY STRINGS AUTO ON OFF)
set(CRBM_WITH_XSMM OFF)
if(NOT CRBM_XSMM STREQUAL "OFF")
  pkg_check_modules(CRBM_LIBXSMM QUIET IMPORTED_TARGET libxsmm)
  if(CRBM_LIBXSMM_FOUND)
    set(CRBM_WITH_XSMM ON)
  elseif(CRBM_XSMM STREQUAL "ON")
    message(FATAL_ERROR "CRBM_XSMM=ON: libxsmm not found (install libxsmm-dev, or -DCRBM_XSMM=OFF)")
  endif()
endif()
message(STATUS "crbm: libxsmm kernels in the CPU backend: ${CRBM_WITH_XSMM}")
find_path(CRBM_CBLAS_INCLUDE_DIR cblas.h
  HINTS /usr/include/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-pthread
        /usr/include/${CMAKE_LIBRARY_ARCHITECTURE} /usr/include/openblas REQUIRED)

include(cmake/EmbedFiles.cmake)

configure_file(include/crbm/version.hpp.in ${PROJECT_BINARY_DIR}/include/crbm/version.hpp @ONLY)

# ---- the library, layer by layer (src/CMakeLists.txt) ------------------------------------------
add_subdirectory(src)

# ---- OpenCL backend plugin (dlopen'ed at run time; the core never links OpenCL) ----------------
if(CRBM_BUILD_OPENCL)
  add_subdirectory(backends/opencl)
endif()

# ---- Python module (python/: the package crbm around the native crbm._crbm) ----------------------
# The interpreter is Debian's /usr/bin/python3 unless -DPython3_EXECUTABLE=... names another: a
# python3 earlier on PATH (pyenv, a virtualenv) may lack NumPy.
set(CRBM_BUILD_PYTHON OFF)
string(TOUPPER "${CRBM_PYTHON}" crbm_python_mode)
if(NOT crbm_python_mode MATCHES "^(AUTO|ON|OFF|TRUE|FALSE|YES|NO|1|0)$")
  message(FATAL_ERROR "CRBM_PYTHON must be AUTO, ON or OFF, not '${CRBM_PYTHON}'")
endif()
if(crbm_python_mode MATCHES "^(ON|TRUE|YES|1)$")
  set(crbm_python_mode ON)
elseif(crbm_python_mode MATCHES "^(OFF|FALSE|NO|0)$")
  set(crbm_python_mode OFF)
endif()
if(NOT crbm_python_mode STREQUAL "OFF")
  set(crbm_python_missing "")
  if((CRBM_SANITIZE OR CRBM_FUZZ) AND crbm_python_mode STREQUAL "AUTO")
    # An instrumented module would need the sanitizer runtime preloaded into the interpreter.
    message(STATUS "crbm: the Python module is not built in sanitizer and fuzz builds (-DCRBM_PYTHON=ON builds it)")
  else()
    if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
      set(Python3_EXECUTABLE /usr/bin/python3)
    endif()
    find_package(Python3 3.7 COMPONENTS Interpreter Development.Module)
    if(NOT Python3_Interpreter_FOUND)
      list(APPEND crbm_python_missing "a Python 3 interpreter (python3)")
    else()
      if(NOT Python3_Development.Module_FOUND)
        list(APPEND crbm_python_missing "the Python headers for ${Python3_EXECUTABLE} (python3-dev)")
      endif()
      execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy" RESULT_VARIABLE crbm_numpy_rc
        OUTPUT_QUIET ERROR_QUIET)
      if(NOT crbm_numpy_rc EQUAL 0)
        list(APPEND crbm_python_missing "NumPy for ${Python3_EXECUTABLE} (python3-numpy)")
      endif()
    endif()
    find_package(pybind11 2.6 CONFIG QUIET)
    if(NOT pybind11_FOUND)
      list(APPEND crbm_python_missing "pybind11 (pybind11-dev)")
    endif()
    if(crbm_python_missing)
      list(JOIN crbm_python_missing ", " crbm_python_missing)
      if(crbm_python_mode STREQUAL "ON")
        message(FATAL_ERROR "CRBM_PYTHON=ON, but the Python module needs ${crbm_python_missing}: "
          "install them (.ci/install-deps does), name another interpreter with -DPython3_EXECUTABLE=..., "
          "or set -DCRBM_PYTHON=OFF")
      endif()
      message(STATUS "crbm: the Python module is not built: missing ${crbm_python_missing} "
        "(.ci/install-deps installs them; -DPython3_EXECUTABLE=... names another interpreter)")
    else()
      set(CRBM_BUILD_PYTHON ON)
      message(STATUS "crbm: the Python module is built for ${Python3_EXECUTABLE} (${Python3_VERSION})")
    endif()
  endif()
endif()
if(CRBM_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# ---- command-line tool ---------------------------------------------------------------------------
if(CRBM_BUILD_CLI)
  find_package(CLI11 CONFIG)
  if(NOT CLI11_FOUND)
    message(FATAL_ERROR "The crbm command-line tool needs CLI11: install libcli11-dev "
      "(.ci/install-deps does), or build the library alone with -DCRBM_BUILD_CLI=OFF")
  endif()
  add_subdirectory(src/cli)
endif()

if(CRBM_BUILD_TESTS)
  enable_testing()
  include(cmake/CrbmTesting.cmake)
endif()
if(CRBM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CRBM_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(CRBM_FUZZ)
  add_subdirectory(fuzz)
endif()
if(CRBM_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# ---- install: library, plugin (beside it, where the library looks first), tool, headers, CMake
# package (find_package(crbm CONFIG) -> crbm::crbm) and pkg-config file ---------------------------
include(CMakePackageConfigHelpers)
install(TARGETS crbm EXPORT crbmTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(CRBM_BUILD_CLI)
  install(TARGETS crbm_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(EXPORT crbmTargets NAMESPACE crbm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/crbm)
configure_package_config_file(cmake/crbmConfig.cmake.in ${PROJECT_BINARY_DIR}/crbmConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/crbm)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/crbmConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/crbmConfig.cmake ${PROJECT_BINARY_DIR}/crbmConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/crbm)
configure_file(cmake/crbm.pc.in ${PROJECT_BINARY_DIR}/crbm.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/crbm.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
# The user API; the implementer's headers (crbm/impl: a backend's interface and the plugin ABI)
# only with `cmake --install BUILD --component implementer`; logging is internal.
install(DIRECTORY include/crbm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp"
  PATTERN "*.h" PATTERN "impl" EXCLUDE PATTERN "log.hpp" EXCLUDE)
install(DIRECTORY include/crbm/impl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/crbm COMPONENT implementer
  EXCLUDE_FROM_ALL FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/include/crbm/version.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/crbm)
