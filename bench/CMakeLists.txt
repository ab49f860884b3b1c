# Benchmark programs: they print figures; nothing here is a test.
add_executable(bench_backend bench_backend.cpp)
target_link_libraries(bench_backend PRIVATE crbm Eigen3::Eigen)
# Plain Eigen is the reference: give it this machine's vector units, as a user's build would.
# (GCC 12 warns falsely inside its own AVX-512 intrinsics headers.)
target_compile_options(bench_backend PRIVATE ${CRBM_WARNINGS} -march=native -Wno-maybe-uninitialized)
