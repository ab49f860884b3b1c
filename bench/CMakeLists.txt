# Benchmark programs: they print figures; nothing here is a test.
add_executable(bench_backend bench_backend.cpp)
target_link_libraries(bench_backend PRIVATE crbm Eigen3::Eigen)
# Plain Eigen is the reference: give it this machine's vector units, as a user's build would.
# (GCC 12 warns falsely inside its own AVX-512 intrinsics headers.)
target_compile_options(bench_backend PRIVATE ${CRBM_WARNINGS} -march=native -Wno-maybe-uninitialized)

# CLBlast parameter timing for backends/opencl/gemm_tuning.cpp (bench/tune_clblast.sh runs it).
if(CRBM_BUILD_OPENCL)
  find_package(OpenCL REQUIRED)
  find_package(CLBlast REQUIRED CONFIG)
  add_executable(tune_clblast tune_clblast.cpp)
  target_link_libraries(tune_clblast PRIVATE OpenCL::OpenCL clblast)
  target_compile_options(tune_clblast PRIVATE ${CRBM_WARNINGS})
endif()
