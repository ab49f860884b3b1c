# Benchmark programs: they print figures; nothing here is a test.
add_executable(bench_backend bench_backend.cpp)
target_link_libraries(bench_backend PRIVATE crbm)
# Plain Eigen is the reference: the same instruction set as the library's CPU backend.
crbm_use_eigen(bench_backend)
target_compile_options(bench_backend PRIVATE ${CRBM_WARNINGS})

# CLBlast parameter timing for backends/opencl/gemm_tuning.cpp (bench/tune_clblast.sh runs it).
if(CRBM_BUILD_OPENCL)
  find_package(OpenCL REQUIRED)
  find_package(CLBlast REQUIRED CONFIG)
  add_executable(tune_clblast tune_clblast.cpp)
  target_link_libraries(tune_clblast PRIVATE OpenCL::OpenCL clblast)
  target_compile_options(tune_clblast PRIVATE ${CRBM_WARNINGS})
endif()
