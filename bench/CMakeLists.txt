# Benchmark programs: they print figures; nothing here is a test.
add_executable(bench_backend bench_backend.cpp)
target_link_libraries(bench_backend PRIVATE crbm)
# Plain Eigen is the reference: the same instruction set as the library's CPU backend.
crbm_use_eigen(bench_backend)
target_compile_options(bench_backend PRIVATE ${CRBM_WARNINGS})

# GEMM kernels at the CD step's shapes (issue 23): the CPU backend's choices (Eigen, libxsmm where
# crbm has it, OpenBLAS) and, where libblis-dev is installed, BLIS, which nothing else uses. The
# per-part kernels run on crbm's own WorkerPool.
add_executable(bench_gemm_kernels gemm_kernels.cpp)
target_link_libraries(bench_gemm_kernels PRIVATE crbm crbm_worker_pool)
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
message(STATUS "crbm: bench_gemm_kernels with BLIS: ${CRBM_BLIS_LIBRARY}")

# The negative chain's cost per path: factored, through stored transposes, collapsed per label
# group (issue 23's part 1, measured before building it), on any backend.
add_executable(bench_chain_costs chain_costs.cpp)
target_link_libraries(bench_chain_costs PRIVATE crbm)
target_compile_options(bench_chain_costs PRIVATE ${CRBM_WARNINGS})

# CLBlast parameter timing for backends/opencl/gemm_tuning.cpp (bench/tune_clblast.sh runs it).
if(CRBM_BUILD_OPENCL)
  find_package(OpenCL REQUIRED)
  find_package(CLBlast REQUIRED CONFIG)
  add_executable(tune_clblast tune_clblast.cpp)
  target_link_libraries(tune_clblast PRIVATE OpenCL::OpenCL clblast)
  target_compile_options(tune_clblast PRIVATE ${CRBM_WARNINGS})
endif()

# Where a clip's foot skate comes from: foot-frames by contact weight, plants, and the vertical
# motion of a foot near the floor (docs/quality.md).
add_executable(bench_foot_contacts foot_contacts.cpp)
target_link_libraries(bench_foot_contacts PRIVATE crbm)
target_compile_options(bench_foot_contacts PRIVATE ${CRBM_WARNINGS})
