# Small programs a user copies from. Each also runs as a test on every backend.
# The shared motion data (examples/shared_data.hpp): ../shared/data beside the source tree.
add_compile_definitions(CRBM_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
add_executable(example_backend_tour backend_tour.cpp)
target_link_libraries(example_backend_tour PRIVATE crbm)
target_compile_options(example_backend_tour PRIVATE ${CRBM_WARNINGS})
if(TARGET crbm-backend-opencl)
  add_dependencies(example_backend_tour crbm-backend-opencl)  # its OpenCL run loads the plugin
endif()

if(CRBM_BUILD_TESTS)
  crbm_cli_test(cpu.example.backend_tour "cpu;example" -DPROGRAM=$<TARGET_FILE:example_backend_tour>
    -DENV=CRBM_BACKEND=cpu -DEXPECT_RC=0 "-DEXPECT=backend cpu.*downloads 2, waits 2")
  if(CRBM_BUILD_OPENCL)
    crbm_cli_test(opencl.example.backend_tour "opencl;example"
      -DPROGRAM=$<TARGET_FILE:example_backend_tour> -DENV=CRBM_BACKEND=opencl -DNEEDS_OPENCL=1
      -DEXPECT_RC=0 "-DEXPECT=backend opencl.*downloads 2, waits 2")
  endif()
endif()

add_executable(example_mit_prediction mit_prediction.cpp)
target_link_libraries(example_mit_prediction PRIVATE crbm)
target_compile_options(example_mit_prediction PRIVATE ${CRBM_WARNINGS})
if(CRBM_BUILD_TESTS)
  # Real data (../shared/data; skipped where absent): the CRBM must beat both baselines.
  crbm_cli_test_each_backend(example.mit_prediction "example;data"
    -DPROGRAM=$<TARGET_FILE:example_mit_prediction> -DENV=CRBM_BACKEND=@BACKEND@
    "-DARGS=--epochs 500 --chains 4 --require-beats-baselines" -DEXPECT_RC=0 "-DEXPECT=AR\\(3\\)")
endif()

add_executable(example_style_check style_check.cpp)
target_link_libraries(example_style_check PRIVATE crbm)
target_compile_options(example_style_check PRIVATE ${CRBM_WARNINGS})
if(CRBM_BUILD_TESTS)
  # Real data (bandai2-walk, 7 styles; skipped where absent): every style's 600 frames finite and
  # never faster than the data's largest joint step; a smooth transition. CPU only: on PoCL the
  # 40 epochs of this small FCRBM take over 10 minutes (per-launch cost; see README, Performance).
  crbm_cli_test(cpu.example.style_check "cpu;example;data" -DPROGRAM=$<TARGET_FILE:example_style_check>
    -DENV=CRBM_BACKEND=cpu -DEXPECT_RC=0 "-DEXPECT=transition .*: smooth")
endif()

# A host application that hands crbm its own OpenCL context (needs the plugin).
if(CRBM_BUILD_OPENCL)
  find_package(OpenCL REQUIRED)
  add_executable(example_opencl_host opencl_host.cpp)
  target_link_libraries(example_opencl_host PRIVATE crbm OpenCL::OpenCL)
  target_compile_options(example_opencl_host PRIVATE ${CRBM_WARNINGS})
  add_dependencies(example_opencl_host crbm-backend-opencl)
  if(CRBM_BUILD_TESTS)
    crbm_cli_test(opencl.example.opencl_host "opencl;example" -DPROGRAM=$<TARGET_FILE:example_opencl_host>
      "-DARGS=--frames 100" -DEXPECT_RC=0 -DNEEDS_OPENCL=1
      "-DEXPECT=transfers in the generation loop: 0 uploads, 0 downloads, 0 waits")
  endif()
endif()
