# Benchmark programs: they print figures; nothing here is a test.
add_executable(bench_backend bench_backend.cpp)
target_link_libraries(bench_backend PRIVATE crbm)
# Plain Eigen is the reference: the same instruction set as the library's CPU backend.
crbm_use_eigen(bench_backend)
target_compile_options(bench_backend PRIVATE ${CRBM_WARNINGS})

# GEMM kernels at the CD step's shapes (issue 23): crbm's, OpenBLAS's, and where installed BLIS
# (libblis-dev, used by nothing else) and libxsmm (libxsmm-dev; looked up here on its own, so that
# it is measured even in a build with CRBM_XSMM=OFF).
add_executable(bench_gemm_kernels gemm_kernels.cpp)
target_link_libraries(bench_gemm_kernels PRIVATE crbm)
target_compile_options(bench_gemm_kernels PRIVATE ${CRBM_WARNINGS})
find_path(CRBM_BLIS_INCLUDE blis.h PATH_SUFFIXES x86_64-linux-gnu/blis-openmp x86_64-linux-gnu/blis-pthread blis)
find_library(CRBM_BLIS_LIBRARY blis PATH_SUFFIXES x86_64-linux-gnu/blis-openmp x86_64-linux-gnu/blis-pthread)
if(CRBM_BLIS_INCLUDE AND CRBM_BLIS_LIBRARY)
  # Opened with dlopen(RTLD_LOCAL), not linked: BLIS exports cblas_sgemm too, and linked it would
  # take the place of OpenBLAS in libcrbm (the "openblas" figures were BLIS's, single-threaded).
  get_filename_component(CRBM_BLIS_REAL ${CRBM_BLIS_LIBRARY} REALPATH)
  target_include_directories(bench_gemm_kernels SYSTEM PRIVATE ${CRBM_BLIS_INCLUDE})
  target_link_libraries(bench_gemm_kernels PRIVATE ${CMAKE_DL_LIBS})
  target_compile_definitions(bench_gemm_kernels PRIVATE CRBM_BENCH_BLIS
    "CRBM_BENCH_BLIS_LIBRARY=\"${CRBM_BLIS_REAL}\"")
endif()
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(CRBM_XSMM QUIET IMPORTED_TARGET libxsmm)
  if(CRBM_XSMM_FOUND)
    # libxsmm falls back to a BLAS sgemm_ for shapes it does not JIT: OpenBLAS, as in the library.
    target_link_libraries(bench_gemm_kernels PRIVATE PkgConfig::CRBM_XSMM BLAS::BLAS)
    target_compile_definitions(bench_gemm_kernels PRIVATE CRBM_BENCH_XSMM)
  endif()
endif()
message(STATUS "crbm: bench_gemm_kernels with BLIS: ${CRBM_BLIS_LIBRARY}, libxsmm: ${CRBM_XSMM_FOUND}")

# CLBlast parameter timing for backends/opencl/gemm_tuning.cpp (bench/tune_clblast.sh runs it).
if(CRBM_BUILD_OPENCL)
  find_package(OpenCL REQUIRED)
  find_package(CLBlast REQUIRED CONFIG)
  add_executable(tune_clblast tune_clblast.cpp)
  target_link_libraries(tune_clblast PRIVATE OpenCL::OpenCL clblast)
  target_compile_options(tune_clblast PRIVATE ${CRBM_WARNINGS})
endif()
