# One set of instruction-set flags for every unit that compiles Eigen, and a guard that keeps it so.
#
# Why: Eigen is header-only. Every object that instantiates it carries its own weak copies of the
# inline functions it uses (Eigen::internal::aligned_malloc / aligned_free, the packet loads and
# stores, the GEMM kernels), and the linker keeps ONE copy of each per binary, the first it meets.
# Hidden visibility does not separate the objects of one shared library. Eigen chooses its
# alignment from the instruction set: 64 bytes with AVX-512, 32 with AVX, 16 with SSE. If one unit
# is compiled with -march=native and another without, the AVX-512 code may end up calling the
# 16-byte aligned_malloc and store a 64-byte packet to memory aligned for SSE: a crash (seen in a
# Debug build, where those helpers are not inlined: SIGSEGV in the first GEMM test, and UBSan's
# "store to misaligned address ... for type '__m512'"). So every Eigen unit of a binary must be
# compiled with the same -m flags and the same EIGEN_* macros.
#
#   crbm_use_eigen(<target> [UNITS_FROM <object library>...])
#     links Eigen with the project's instruction-set flags (CRBM_ISA_OPTIONS) onto every source of
#     <target> and of the OBJECT libraries whose objects it links, and adds the guard: before <target> links, each of its objects that defines an
#     Eigen symbol must have been compiled with the same -m flags and EIGEN_* macros (read from
#     compile_commands.json), or the build stops and names the two objects and their flags.
#
# The guard runs before the link (PRE_LINK), so a failing check leaves no binary behind and the
# next build checks again. It needs compile_commands.json (Makefile and Ninja generators); with
# other generators it says it cannot check and passes.

set(CRBM_EIGEN_UNITS_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/CheckEigenUnits.cmake)

function(crbm_use_eigen target)
  cmake_parse_arguments(E "" "" "UNITS_FROM" ${ARGN})
  if(NOT TARGET Eigen3::Eigen)
    find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  endif()
  set(objects "$<TARGET_OBJECTS:${target}>")
  foreach(unit_target IN ITEMS ${target} ${E_UNITS_FROM})
    target_link_libraries(${unit_target} PRIVATE Eigen3::Eigen)
    target_compile_options(${unit_target} PRIVATE ${CRBM_ISA_OPTIONS})
    set_target_properties(${unit_target} PROPERTIES EXPORT_COMPILE_COMMANDS ON)
  endforeach()
  foreach(lib IN LISTS E_UNITS_FROM)
    list(APPEND objects "$<TARGET_OBJECTS:${lib}>")
  endforeach()
  add_custom_command(TARGET ${target} PRE_LINK
    COMMAND ${CMAKE_COMMAND} "-DTARGET=${target}" "-DOBJECTS=$<JOIN:${objects},|>"
            "-DCOMMANDS=${CMAKE_BINARY_DIR}/compile_commands.json" "-DNM=${CMAKE_NM}"
            -P ${CRBM_EIGEN_UNITS_SCRIPT}
    COMMENT "Checking that every Eigen unit of ${target} has the same instruction set"
    VERBATIM)
endfunction()
