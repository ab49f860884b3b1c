# Runs a program (default: the crbm tool) and checks its exit code and output (stdout + stderr).
#   -DCRBM=<crbm tool> [-DPROGRAM=<other program>] -DARGS="a b" [-DENV="K=V;K2=V2"] -DEXPECT_RC=0|1|nonzero [-DEXPECT=<regex>]
#   [-DNEEDS_OPENCL=1]  skip (CRBM_SKIP:) where no OpenCL device is available, fail if
#                       CRBM_REQUIRE_OPENCL=1
#   [-DISOLATE_CORE=<libcrbm.so>]  run against a copy of libcrbm in an empty folder, so the
#                       plugin beside the core library is out of reach
separate_arguments(args UNIX_COMMAND "${ARGS}")
set(env_args "")
foreach(kv IN LISTS ENV)
  list(APPEND env_args "${kv}")
endforeach()

if(NEEDS_OPENCL)
  execute_process(COMMAND ${CRBM} backends OUTPUT_VARIABLE listing ERROR_VARIABLE listing)
  if(NOT listing MATCHES "opencl +available")
    if("$ENV{CRBM_REQUIRE_OPENCL}" STREQUAL "1")
      message(FATAL_ERROR "OpenCL is required (CRBM_REQUIRE_OPENCL=1) but unavailable:\n${listing}")
    endif()
    message("CRBM_SKIP: no OpenCL device here")
    return()
  endif()
endif()

if(ISOLATE_CORE)
  get_filename_component(core_dir "${ISOLATE_CORE}" DIRECTORY)
  string(RANDOM LENGTH 8 tag)
  set(isolated "${CMAKE_CURRENT_BINARY_DIR}/isolated-core-${tag}")
  file(MAKE_DIRECTORY "${isolated}")
  file(GLOB core_files "${core_dir}/libcrbm.so*")
  file(COPY ${core_files} DESTINATION "${isolated}")
  list(APPEND env_args "LD_LIBRARY_PATH=${isolated}")
endif()

if(NOT PROGRAM)
  set(PROGRAM ${CRBM})
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E env ${env_args} ${PROGRAM} ${args}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(ISOLATE_CORE)
  file(REMOVE_RECURSE "${isolated}")
endif()
set(all "${out}${err}")
message("${PROGRAM} ${ARGS} [${ENV}] -> exit ${rc}\n${all}")

if(EXPECT_RC STREQUAL "nonzero")
  if(rc EQUAL 0)
    message(FATAL_ERROR "expected a non-zero exit code")
  endif()
elseif(NOT rc STREQUAL EXPECT_RC)
  message(FATAL_ERROR "expected exit code ${EXPECT_RC}, got ${rc}")
endif()
if(DEFINED EXPECT AND NOT all MATCHES "${EXPECT}")
  message(FATAL_ERROR "output does not match '${EXPECT}'")
endif()
if(all MATCHES "Segmentation|Aborted|terminate called|core dumped")
  message(FATAL_ERROR "the tool crashed")
endif()
