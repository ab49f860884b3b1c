# libFuzzer targets (cmake -DCRBM_FUZZ=ON with clang; fuzz/run.sh does it all). The library is
# built with -fsanitize=fuzzer-no-link,address,undefined; only these programs get libFuzzer's main.
foreach(target fuzz_bvh fuzz_model fuzz_csv fuzz_labels fuzz_mat)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE crbm)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer ${CRBM_WARNINGS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE crbm)
target_compile_options(fuzz_make_seeds PRIVATE ${CRBM_WARNINGS})
