# The helpers that register crbm's command-line and program tests (tests/, examples/), included
# by the top-level CMakeLists.txt when CRBM_BUILD_TESTS is on. run_expect.cmake (tests/) runs one.
# crbm_cli_test(<name> <labels> -DARGS=... -DEXPECT_RC=... [-DEXPECT=regex] [-DENV=K=V\;...]
#   [-DNEEDS_OPENCL=1] [-DPROGRAM=<other program>]): run a program, check exit code and output.
# (cmake -D... -P script: the -D options must come before -P.)
function(crbm_cli_test name labels)
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DCRBM=$<TARGET_FILE:crbm_cli> ${ARGN}
    -P ${PROJECT_SOURCE_DIR}/tests/run_expect.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "${labels}" SKIP_REGULAR_EXPRESSION "CRBM_SKIP:")
endfunction()
# The backends the tests run on: the OpenCL tests exist only where its plugin is built.
set(CRBM_TEST_BACKENDS cpu)
if(CRBM_BUILD_OPENCL)
  list(APPEND CRBM_TEST_BACKENDS opencl)
endif()
# crbm_cli_test_each_backend(<suffix> <labels> ...): cpu.<suffix> and opencl.<suffix>, with
# "@BACKEND@" in the arguments replaced by the backend's name; the OpenCL one needs a device.
function(crbm_cli_test_each_backend suffix labels)
  foreach(backend IN LISTS CRBM_TEST_BACKENDS)
    string(REPLACE "@BACKEND@" "${backend}" args "${ARGN}")
    set(needs "")
    if(backend STREQUAL "opencl")
      set(needs -DNEEDS_OPENCL=1)
    endif()
    crbm_cli_test(${backend}.${suffix} "${backend};${labels}" ${args} ${needs})
  endforeach()
endfunction()
