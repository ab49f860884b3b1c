# Catch2 tests, registered in CTest once per backend: names carry the backend (cpu.*, opencl.*)
# and so do the labels. Where no OpenCL platform exists the OpenCL tests report skipped
# (CRBM_SKIP:); with CRBM_REQUIRE_OPENCL=1 (set by .ci/run) they fail instead.
find_package(Catch2 REQUIRED)
include(Catch)

add_library(crbm_test_harness STATIC test_main.cpp harness.cpp)
target_link_libraries(crbm_test_harness PUBLIC crbm Catch2::Catch2)
target_include_directories(crbm_test_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/cl
  ${PROJECT_SOURCE_DIR}/examples)  # examples/shared_data.hpp
target_compile_options(crbm_test_harness PUBLIC ${CRBM_WARNINGS})
target_compile_definitions(crbm_test_harness PUBLIC CRBM_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

set(CRBM_TEST_ENV "CRBM_CL_CACHE_DIR=${PROJECT_BINARY_DIR}/cl-cache")

# crbm_discover(<program> <prefix> <catch spec> <label> [the program's own arguments]):
# registers the program's cases matching the spec, each named <prefix><case> with the CTest label
# <label>. Cases tagged [slow] (a minute or more at -O0 or under a sanitizer) are
# labelled <label>-slow instead: `-L cpu` still selects them and `-LE slow` leaves them out, as
# the Debug and ASan configurations do (docs/testing.md). (One label, because
# catch_discover_tests flattens a list of labels into separate words.)
# A discovery whose spec matches no case warns at every build, so a tag's discovery is added only
# where the program's sources use the tag. Every registered case runs with `-w NoTests`: a name
# Catch cannot match (a `;` splits it in CMake) fails instead of passing with no test run.
function(crbm_program_has_tag program tag out)
  get_target_property(sources ${program} SOURCES)
  set(found FALSE)
  foreach(source IN LISTS sources)
    get_filename_component(path ${source} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
    file(READ ${path} text)
    string(FIND "${text}" "[${tag}]" at)
    if(NOT at EQUAL -1)
      set(found TRUE)
    endif()
  endforeach()
  set(${out} ${found} PARENT_SCOPE)
endfunction()
function(crbm_discover program prefix spec label)  # ARGN: the program's own arguments
  catch_discover_tests(${program} TEST_PREFIX "${prefix}" TEST_SPEC "${spec}~[slow]"
    EXTRA_ARGS -w NoTests ${ARGN} PROPERTIES LABELS ${label} SKIP_REGULAR_EXPRESSION "CRBM_SKIP:" ENVIRONMENT "${CRBM_TEST_ENV}")
  crbm_program_has_tag(${program} slow has_slow)
  if(has_slow)
    catch_discover_tests(${program} TEST_PREFIX "${prefix}" TEST_SPEC "${spec}[slow]"
      EXTRA_ARGS -w NoTests ${ARGN} PROPERTIES LABELS ${label}-slow SKIP_REGULAR_EXPRESSION "CRBM_SKIP:" ENVIRONMENT "${CRBM_TEST_ENV}")
  endif()
endfunction()

# A test program whose cases run on every backend of CRBM_TEST_BACKENDS; cases tagged [cross]
# compare CPU with OpenCL in one process and are registered once, as opencl.cross.*.
function(crbm_backend_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE crbm_test_harness)
  foreach(backend IN LISTS CRBM_TEST_BACKENDS)
    crbm_discover(${name} "${backend}." "~[cross]" ${backend} --backend ${backend})
  endforeach()
  crbm_program_has_tag(${name} cross has_cross)
  if(CRBM_BUILD_OPENCL)
    add_dependencies(${name} crbm-backend-opencl)
    if(has_cross)  # (no [cross] case is [slow])
      catch_discover_tests(${name} TEST_PREFIX "opencl.cross." TEST_SPEC "[cross]"
        EXTRA_ARGS -w NoTests PROPERTIES LABELS opencl SKIP_REGULAR_EXPRESSION "CRBM_SKIP:" ENVIRONMENT "${CRBM_TEST_ENV}")
    endif()
  endif()
endfunction()

crbm_backend_test(test_ops test_ops.cpp)
# Eigen through the same gemm cases: auto (above) runs libxsmm's kernels, where crbm has them, on
# every product they take (xsmm is the same choice), and Eigen on the rest.
add_test(NAME cpu.gemm_eigen COMMAND test_ops --backend cpu "[gemm]")
set_tests_properties(cpu.gemm_eigen PROPERTIES LABELS cpu ENVIRONMENT "${CRBM_TEST_ENV};CRBM_CPU_GEMM=eigen")
crbm_backend_test(test_models test_models.cpp)
crbm_backend_test(test_training test_training.cpp)
target_link_libraries(test_training PRIVATE Threads::Threads)

crbm_backend_test(test_io test_io.cpp)
crbm_backend_test(test_library test_library.cpp)

# test_cpu_threads tests the CPU backend's WorkerPool directly (libcrbm keeps it hidden): it links
# the internal target's objects.
add_executable(test_core test_core.cpp test_motion.cpp test_quality.cpp test_foot_cleanup.cpp test_cpu_threads.cpp)
target_link_libraries(test_core PRIVATE crbm_test_harness crbm_worker_pool)
if(CRBM_WITH_XSMM)  # which answer CRBM_CPU_GEMM=xsmm must give
  target_compile_definitions(test_core PRIVATE CRBM_TEST_WITH_XSMM)
endif()
crbm_discover(test_core "core." "" core)

# ---- the command line, the plugin boundary and the link rule ------------------------------------
crbm_cli_test(cpu.cli.info "cpu;cli" -DARGS=info -DEXPECT_RC=0 "-DEXPECT=backend: cpu")
crbm_cli_test(cpu.cli.backends "cpu;cli" -DARGS=backends -DEXPECT_RC=0 "-DEXPECT=cpu +available")
crbm_cli_test(cpu.cli.bogus_backend "cpu;cli" -DARGS=info -DENV=CRBM_BACKEND=bogus -DEXPECT_RC=1
  "-DEXPECT=valid choices: cpu, opencl")
crbm_cli_test(cpu.cli.bad_subcommand "cpu;cli" -DARGS=frobnicate -DEXPECT_RC=nonzero "-DEXPECT=frobnicate")

# The OpenCL tests: the plugin, its programs, the CPU-against-OpenCL comparisons and the plugin
# boundary. A build without the plugin checks instead that asking for it says why it is missing.
if(CRBM_BUILD_OPENCL)
  add_executable(test_cross_backend test_cross_backend.cpp)
  target_link_libraries(test_cross_backend PRIVATE crbm_test_harness)
  add_dependencies(test_cross_backend crbm-backend-opencl)
  crbm_discover(test_cross_backend "opencl.cross." "" opencl)

  find_package(OpenCL REQUIRED)
  # The OpenCL tests also use the plugin's program cache (crbm_opencl_common), to make it fail a
  # build on purpose.
  add_executable(test_opencl test_opencl.cpp)
  target_link_libraries(test_opencl PRIVATE crbm_test_harness crbm_opencl_common)
  add_dependencies(test_opencl crbm-backend-opencl)
  crbm_discover(test_opencl "opencl." "" opencl --backend opencl)

  # A stand-in plugin with a wrong ABI version, in a folder of its own.
  add_library(fake_abi_plugin MODULE fake_abi_plugin.cpp)
  target_link_libraries(fake_abi_plugin PRIVATE crbm)
  set_target_properties(fake_abi_plugin PROPERTIES OUTPUT_NAME crbm-backend-opencl
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fake-plugin)

  crbm_cli_test(opencl.cli.info "opencl;cli" -DARGS=info -DENV=CRBM_BACKEND=OpenCL -DEXPECT_RC=0
    "-DEXPECT=backend: opencl" -DNEEDS_OPENCL=1)
  crbm_cli_test(opencl.cli.backends "opencl;cli" -DARGS=backends -DEXPECT_RC=0
    "-DEXPECT=opencl +available" -DNEEDS_OPENCL=1)
  crbm_cli_test(opencl.cli.no_platform "opencl;cli" -DARGS=info
    "-DENV=CRBM_BACKEND=opencl\;OCL_ICD_VENDORS=/nonexistent" -DEXPECT_RC=1
    "-DEXPECT=no OpenCL platform found")
  crbm_cli_test(opencl.cli.bad_device_spec "opencl;cli" -DARGS=info
    "-DENV=CRBM_BACKEND=opencl\;CRBM_OPENCL_DEVICE=nosuchplatform:GPU" -DEXPECT_RC=1
    "-DEXPECT=no OpenCL device matches" -DNEEDS_OPENCL=1)
  crbm_cli_test(opencl.cli.bad_device_type "opencl;cli" -DARGS=info
    "-DENV=CRBM_BACKEND=opencl\;CRBM_OPENCL_DEVICE=:FPGA" -DEXPECT_RC=1
    "-DEXPECT=not one of CPU, GPU" -DNEEDS_OPENCL=1)
  crbm_cli_test(opencl.cli.cache_dir_is_a_file "opencl;cli" -DARGS=info
    "-DENV=CRBM_BACKEND=opencl\;CRBM_CL_CACHE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt"
    -DEXPECT_RC=1 "-DEXPECT=is not a directory" -DNEEDS_OPENCL=1)
  crbm_cli_test(opencl.cli.wrong_abi_plugin "opencl;cli" -DARGS=info
    "-DENV=CRBM_BACKEND=opencl\;CRBM_BACKEND_PATH=${CMAKE_CURRENT_BINARY_DIR}/fake-plugin"
    -DEXPECT_RC=1 "-DEXPECT=plugin ABI version 999")
  # The stored CLBlast parameters are applied on PoCL's CPU device (the log says which).
  crbm_cli_test(opencl.cli.clblast_tuning "opencl;cli" -DARGS=info "-DENV=CRBM_BACKEND=opencl\;CRBM_LOG=debug"
    -DEXPECT_RC=0 "-DEXPECT=CLBlast: XgemmDirect parameters for Portable Computing Language" -DNEEDS_OPENCL=1)
  # Our tiled GEMM kernels run on PoCL's CPU device by default; CRBM_OPENCL_GEMM picks CLBlast's,
  # whose path (GPUs, and the shapes ours leave) the same gemm cases check; a bad value is refused.
  crbm_cli_test(opencl.cli.gemm_choice "opencl;cli" -DARGS=info "-DENV=CRBM_BACKEND=opencl\;CRBM_LOG=debug"
    -DEXPECT_RC=0 "-DEXPECT=GEMM: crbm's tiled kernels" -DNEEDS_OPENCL=1)
  crbm_cli_test(opencl.cli.bad_gemm_choice "opencl;cli" -DARGS=info
    "-DENV=CRBM_BACKEND=opencl\;CRBM_OPENCL_GEMM=cublas" -DEXPECT_RC=1
    "-DEXPECT=not one of: auto, crbm, clblast" -DNEEDS_OPENCL=1)
  add_test(NAME opencl.clblast_gemm COMMAND test_ops --backend opencl "[gemm]")
  set_tests_properties(opencl.clblast_gemm PROPERTIES LABELS opencl SKIP_REGULAR_EXPRESSION "CRBM_SKIP:"
    ENVIRONMENT "${CRBM_TEST_ENV};CRBM_OPENCL_GEMM=clblast")
  # A plugin folder without the plugin, and libcrbm copied away from its own plugin.
  crbm_cli_test(opencl.cli.missing_plugin "opencl;cli" -DARGS=info -DISOLATE_CORE=$<TARGET_FILE:crbm>
    "-DENV=CRBM_BACKEND=opencl\;CRBM_BACKEND_PATH=${CMAKE_CURRENT_BINARY_DIR}/empty-plugin-dir"
    -DEXPECT_RC=1 "-DEXPECT=could not be loaded")
else()
  crbm_cli_test(cpu.cli.opencl_not_built "cpu;cli" -DARGS=info -DENV=CRBM_BACKEND=opencl -DEXPECT_RC=1
    "-DEXPECT=could not be loaded.*built without its OpenCL backend, CRBM_BUILD_OPENCL=OFF")
endif()

add_test(NAME core.no_opencl_link
  COMMAND ${CMAKE_COMMAND} -DFILES=$<TARGET_FILE:crbm>\;$<TARGET_FILE:crbm_cli>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_no_opencl_link.cmake)
set_tests_properties(core.no_opencl_link PROPERTIES LABELS core)

# ---- crbm data and the train / generate / predict / demo workflow (tests/cli_tests.cmake) --------
include(cli_tests.cmake)

# ---- the C API, from C ----------------------------------------------------------------------------
add_executable(test_c_api test_c_api.c)
target_link_libraries(test_c_api PRIVATE crbm m)
set_target_properties(test_c_api PROPERTIES C_STANDARD 99)
crbm_cli_test_each_backend(c_api c_api -DPROGRAM=$<TARGET_FILE:test_c_api> -DENV=CRBM_BACKEND=@BACKEND@
  "-DARGS=${WF}/m.crbm ${WF}/data/synthetic_brisk_2.bvh ${WF}/data" -DEXPECT_RC=0 "-DEXPECT=[0-9]+ passed, 0 failed")
foreach(backend IN LISTS CRBM_TEST_BACKENDS)
  set_tests_properties(${backend}.c_api PROPERTIES FIXTURES_REQUIRED wf_model)
endforeach()
# Long runs through the C API (docs/reliability.md has the full runs' figures): one generator for
# 100,000 frames, 64 generators in one process, 8 host threads each with its own backend and model.
# Their model: crbm demo's quick FCRBM on the built-in gaits (100 epochs, a few seconds), whose
# motion walks (the workflow's tiny test model settles into a still pose, which is its right).
add_test(NAME cpu.reliability.long_run_model COMMAND $<TARGET_FILE:crbm_cli> demo --epochs 100 --frames 30
  --quiet -o ${CMAKE_CURRENT_BINARY_DIR}/long_run)
set_tests_properties(cpu.reliability.long_run_model PROPERTIES LABELS "cpu;reliability;slow"
  FIXTURES_SETUP long_run_model)
add_executable(long_run long_run.c)
target_link_libraries(long_run PRIVATE crbm m Threads::Threads)
set_target_properties(long_run PROPERTIES C_STANDARD 99)
# CPU: 100,000 frames and 64 x 1,000; OpenCL (PoCL, about 5x slower here): 30,000 and 64 x 300.
set(long_run_cpu_single "single 100000")
set(long_run_cpu_many "many 64 1000")
set(long_run_cpu_threads "threads 8 1000")
set(long_run_opencl_single "single 30000")
set(long_run_opencl_many "many 64 300")
set(long_run_opencl_threads "threads 8 300")
foreach(backend IN LISTS CRBM_TEST_BACKENDS)
  set(needs "")
  if(backend STREQUAL "opencl")
    set(needs -DNEEDS_OPENCL=1)
  endif()
  foreach(name IN ITEMS single many threads)
    # Labelled slow: instrumented or at -O0 they take many minutes (.ci/sanitize runs the threads
    # case under TSan itself).
    crbm_cli_test(${backend}.reliability.long_run_${name} "${backend};reliability;c_api;slow"
      -DPROGRAM=$<TARGET_FILE:long_run> -DENV=CRBM_BACKEND=${backend} ${needs}
      "-DARGS=${CMAKE_CURRENT_BINARY_DIR}/long_run/demo.crbm ${long_run_${backend}_${name}}"
      -DEXPECT_RC=0 "-DEXPECT=long run OK")
    set_tests_properties(${backend}.reliability.long_run_${name} PROPERTIES FIXTURES_REQUIRED long_run_model)
  endforeach()
endforeach()

# ---- the Python module (pytest, tests/python) -----------------------------------------------------
# <backend>.python: everything not marked `data`, on each backend; cpu.python.data: the shared
# bandai2 takes. An OpenCL run without a device prints CRBM_SKIP (a failure with CRBM_REQUIRE_OPENCL=1).
if(CRBM_BUILD_PYTHON)
  set(crbm_pytest ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider -rs ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set(crbm_python_env PYTHONPATH=${PROJECT_BINARY_DIR}/python CRBM_CLI=$<TARGET_FILE:crbm_cli>
    CRBM_TEST_DATA=${CRBM_TEST_DATA} PYTHONDONTWRITEBYTECODE=1)
  foreach(backend IN LISTS CRBM_TEST_BACKENDS)
    add_test(NAME ${backend}.python COMMAND ${crbm_pytest} -m "not data")
    set_tests_properties(${backend}.python PROPERTIES LABELS "${backend};python"
      ENVIRONMENT "${crbm_python_env};CRBM_TEST_BACKEND=${backend}" SKIP_REGULAR_EXPRESSION "CRBM_SKIP:")
  endforeach()
  add_test(NAME cpu.python.data COMMAND ${crbm_pytest} -m data)
  set_tests_properties(cpu.python.data PROPERTIES LABELS "cpu;python;data"
    ENVIRONMENT "${crbm_python_env};CRBM_TEST_BACKEND=cpu" SKIP_REGULAR_EXPRESSION "CRBM_SKIP:")
  # The example, as the README runs it (a few epochs: the demo's own length is for people).
  add_test(NAME cpu.python.style_walk COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/style_walk.py
    --epochs 3 --frames 60 -o ${CMAKE_CURRENT_BINARY_DIR}/style_walk)
  set_tests_properties(cpu.python.style_walk PROPERTIES LABELS "cpu;python;example"
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;CRBM_BACKEND=cpu;PYTHONDONTWRITEBYTECODE=1"
    PASS_REGULAR_EXPRESSION "wrote 7 BVH files")
  # bench/one_step_feet.py (docs/quality.md) on the workflow's model and takes: a row per style.
  add_test(NAME cpu.python.one_step_feet COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/one_step_feet.py
    ${WF}/m.crbm --train ${WF}/data ${WF}/data)
  set_tests_properties(cpu.python.one_step_feet PROPERTIES FIXTURES_REQUIRED "wf_model;wf_data"
    LABELS "cpu;python;workflow" ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;CRBM_BACKEND=cpu;PYTHONDONTWRITEBYTECODE=1"
    PASS_REGULAR_EXPRESSION "feature scale unit.*normal +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9]+")
  # bench/root_drift.py (docs/quality.md) on the workflow's model: a row per style, then the worst.
  add_test(NAME cpu.python.root_drift COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/root_drift.py
    --frames 80 --train ${WF}/data ${WF}/m.crbm)
  set_tests_properties(cpu.python.root_drift PROPERTIES FIXTURES_REQUIRED "wf_model;wf_data"
    LABELS "cpu;python;workflow" ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;CRBM_BACKEND=cpu;PYTHONDONTWRITEBYTECODE=1"
    PASS_REGULAR_EXPRESSION "normal +[-+][0-9.]+ +[-+][0-9.]+ +[-+][0-9.]+.*largest \\|drift\\| [0-9.]+ \\([a-z]+ [A-Za-z_]+\\.(height|tilt_x|tilt_z)\\)")
  # bench/root_drift.py on takes (no model): each prints its stance level's change, and a take's
  # planted feet keep their level (under 1 cm; the bandai2 takes 0.6 at most, docs/quality.md).
  add_test(NAME cpu.python.root_drift_takes COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/root_drift.py
    ${WF}/data/synthetic_brisk_1.bvh ${WF}/data/synthetic_stiff_2.bvh)
  set_tests_properties(cpu.python.root_drift_takes PROPERTIES FIXTURES_REQUIRED "wf_data"
    LABELS "cpu;python;workflow" ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;CRBM_BACKEND=cpu;PYTHONDONTWRITEBYTECODE=1"
    PASS_REGULAR_EXPRESSION "synthetic_brisk_1.bvh: stance +[-+]0\\.[0-9]+\n.*synthetic_stiff_2.bvh: stance +[-+]0\\.[0-9]+\n")
  # A missing file is one line and exit 1 from the bench scripts, not a traceback.
  crbm_cli_test(cpu.python.bench_missing_file "cpu;python;cli" -DPROGRAM=${Python3_EXECUTABLE}
    "-DENV=PYTHONPATH=${PROJECT_BINARY_DIR}/python;CRBM_BACKEND=cpu;PYTHONDONTWRITEBYTECODE=1"
    "-DARGS=${PROJECT_SOURCE_DIR}/bench/root_drift.py --train x.bvh ${CMAKE_CURRENT_BINARY_DIR}/no_such_model.crbm"
    -DEXPECT_RC=1 "-DEXPECT=^root_drift.py: error: .*No such file or directory: '[^']*no_such_model.crbm'")
endif()

# Install into a temporary prefix and build a consumer project (C++ and C) against it, and import
# the Python module from there with the build tree out of the way.
add_test(NAME core.install_and_consume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh
  ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} "${CRBM_SANITIZE}" "${CRBM_BUILD_OPENCL}"
  "$<$<BOOL:${CRBM_BUILD_PYTHON}>:${Python3_EXECUTABLE}>" "${CRBM_PYTHON_INSTALL_DIR}")
set_tests_properties(core.install_and_consume PROPERTIES LABELS "core;install" RUN_SERIAL TRUE)
# The same consumer with crbm built inside it by add_subdirectory (the library alone: 2-3 minutes).
add_test(NAME core.subproject_consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/subproject_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(core.subproject_consumer PROPERTIES LABELS "core;install;slow" RUN_SERIAL TRUE)

# The build-time guard against Eigen compiled two ways in one binary (cmake/EigenUnits.cmake): a
# small project with two Eigen units builds when they agree and stops when one has its own
# alignment macro or instruction set.
foreach(mismatch none align isa)
  if(mismatch STREQUAL "isa" AND NOT CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    continue()  # -mavx2 is an x86 flag
  endif()
  add_test(NAME core.eigen_guard.${mismatch} COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
    ${CMAKE_CURRENT_SOURCE_DIR}/eigen_guard ${CMAKE_CURRENT_BINARY_DIR}/eigen_guard_${mismatch}
    --build-generator ${CMAKE_GENERATOR}
    --build-options -DCRBM_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DMISMATCH=${mismatch}
      -DCMAKE_BUILD_TYPE=Debug)
  if(mismatch STREQUAL "none")
    set_tests_properties(core.eigen_guard.none PROPERTIES
      PASS_REGULAR_EXPRESSION "two_units: 2 Eigen units, all with: \\(none\\)")
  else()
    set_tests_properties(core.eigen_guard.${mismatch} PROPERTIES
      PASS_REGULAR_EXPRESSION "Eigen is compiled two ways in one binary:.*first_unit.cpp.o: .*second_unit.cpp.o: ")
  endif()
  set_tests_properties(core.eigen_guard.${mismatch} PROPERTIES LABELS "core;build")
endforeach()

# The layer guard (cmake/Layers.cmake), as the library uses it: a small project with two layers
# builds when the lower one uses nothing above it, and stops when it includes the upper one's
# header (it is not visible: a compile error) or calls it through its own forward declaration
# (the check before linking names the symbol and both layers).
foreach(violation none include call)
  add_test(NAME core.layer_guard.${violation} COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
    ${CMAKE_CURRENT_SOURCE_DIR}/layer_guard ${CMAKE_CURRENT_BINARY_DIR}/layer_guard_${violation}
    --build-generator ${CMAKE_GENERATOR}
    --build-options -DCRBM_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DVIOLATION=${violation})
  set_tests_properties(core.layer_guard.${violation} PROPERTIES LABELS "core;build")
endforeach()
set_tests_properties(core.layer_guard.none PROPERTIES
  PASS_REGULAR_EXPRESSION "two_layers: 2 layers, no call up the order")
set_tests_properties(core.layer_guard.include PROPERTIES
  PASS_REGULAR_EXPRESSION "low.cpp.*crbm/high.hpp: No such file")
set_tests_properties(core.layer_guard.call PROPERTIES
  PASS_REGULAR_EXPRESSION "a layer calls a layer it may not use:.*low: low.cpp.o uses crbm::high_value\\(\\), defined in layer high")

# Command-line tests that take a minute or more at -O0 or under a sanitizer (the
# Catch cases tagged [slow] have this label too): the Debug and ASan configurations leave
# them out; the default and portable ones run them.
set_property(TEST cpu.workflow.demo cpu.viewer.chromium cpu.kill_while_writing cpu.cli.bench_scaling
  cpu.workflow.predict APPEND PROPERTY LABELS slow)

# The tests' output patterns. A ';' in a pattern makes it a list of patterns, and the test passes
# when any one of them matches, so a check written as one pattern would check only a part of the
# output: configuring stops on such a pattern (write [;] for a semicolon). A pattern that does not
# compile never matches: CTest names it when it reads the tests, and core.test_patterns fails.
set(crbm_test_dirs ${CMAKE_CURRENT_SOURCE_DIR})  # and examples/: the only folders with tests
if(CRBM_BUILD_EXAMPLES)
  list(APPEND crbm_test_dirs ${PROJECT_SOURCE_DIR}/examples)
endif()
foreach(dir IN LISTS crbm_test_dirs)
  get_property(crbm_tests DIRECTORY ${dir} PROPERTY TESTS)
  foreach(t IN LISTS crbm_tests)
    foreach(kind PASS FAIL SKIP)
      get_test_property(${t} ${kind}_REGULAR_EXPRESSION patterns)
      list(LENGTH patterns n)
      if(patterns AND n GREATER 1)
        message(FATAL_ERROR "test ${t}: its ${kind}_REGULAR_EXPRESSION holds a ';', which splits it "
          "into ${n} patterns, any one of which would do; write [;] for a semicolon")
      endif()
    endforeach()
  endforeach()
endforeach()
add_test(NAME core.test_patterns COMMAND ${CMAKE_CTEST_COMMAND} -N WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
set_tests_properties(core.test_patterns PROPERTIES LABELS "core;build"
  FAIL_REGULAR_EXPRESSION "RegularExpression" PASS_REGULAR_EXPRESSION "Total Tests: [1-9]")
