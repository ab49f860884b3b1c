# cmake -DTARGET=<name> -DOBJECTS=<obj>|<obj>|... -DCOMMANDS=<compile_commands.json> -DNM=<nm>
#       -P CheckEigenUnits.cmake
cmake_policy(VERSION 3.25)
# Fails when two objects of one binary that define Eigen symbols were compiled with different
# instruction-set flags (-m...) or EIGEN_* macros. Why that breaks a binary: EigenUnits.cmake.
if(NOT EXISTS "${COMMANDS}")
  message(STATUS "${TARGET}: no compile_commands.json (this generator does not write it), "
                 "the Eigen instruction-set check is skipped")
  return()
endif()
if(NOT NM)
  message(FATAL_ERROR "${TARGET}: the Eigen instruction-set check needs nm (binutils)")
endif()

file(READ "${COMMANDS}" json)
string(JSON count LENGTH "${json}")
math(EXPR last "${count} - 1")
set(known "")
foreach(i RANGE ${last})
  string(JSON dir GET "${json}" ${i} directory)
  string(JSON command GET "${json}" ${i} command)
  # The object: the "output" field where the generator writes one (Ninja), else the -o argument.
  string(JSON out ERROR_VARIABLE no_output GET "${json}" ${i} output)
  if(no_output)
    if(NOT command MATCHES " -o ([^ ]+)")
      continue()
    endif()
    set(out "${CMAKE_MATCH_1}")
  endif()
  if(NOT IS_ABSOLUTE "${out}")
    set(out "${dir}/${out}")
  endif()
  file(TO_CMAKE_PATH "${out}" out)
  string(MD5 key "${out}")
  set(command_${key} "${command}")
  list(APPEND known ${key})
endforeach()

string(REPLACE "|" ";" objects "${OBJECTS}")
set(first_object "")
set(first_flags "")
set(eigen_units 0)
foreach(object IN LISTS objects)
  file(TO_CMAKE_PATH "${object}" object)
  string(MD5 key "${object}")
  if(NOT key IN_LIST known)
    message(FATAL_ERROR "${TARGET}: ${object} is not in ${COMMANDS}: re-run cmake")
  endif()
  execute_process(COMMAND "${NM}" --defined-only "${object}" OUTPUT_VARIABLE symbols
    RESULT_VARIABLE rc ERROR_VARIABLE nm_error)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${TARGET}: ${NM} failed on ${object}: ${nm_error}")
  endif()
  # Itanium mangling writes the namespace Eigen as "5Eigen".
  string(FIND "${symbols}" "5Eigen" at)
  if(at EQUAL -1)
    continue()
  endif()
  math(EXPR eigen_units "${eigen_units} + 1")
  string(REGEX MATCHALL "(^| )(-m[^ ]+|-DEIGEN_[^ ]+|-UEIGEN_[^ ]+)" flags " ${command_${key}}")
  string(REPLACE " " "" flags "${flags}")
  list(SORT flags)
  list(REMOVE_DUPLICATES flags)
  list(JOIN flags " " flags)
  if(flags STREQUAL "")
    set(flags "(none)")
  endif()
  if(first_object STREQUAL "")
    set(first_object "${object}")
    set(first_flags "${flags}")
  elseif(NOT flags STREQUAL first_flags)
    get_filename_component(a "${first_object}" NAME)
    get_filename_component(b "${object}" NAME)
    message(FATAL_ERROR
      "${TARGET}: Eigen is compiled two ways in one binary:\n"
      "  ${a}: ${first_flags}\n"
      "  ${b}: ${flags}\n"
      "The linker keeps one copy of Eigen's inline helpers for both (aligned_malloc among them), "
      "and code built for one instruction set then runs on memory aligned for another "
      "(cmake/EigenUnits.cmake says more). Give every Eigen unit of ${TARGET} the same -m flags "
      "and EIGEN_* macros: crbm_use_eigen(${TARGET}) does, unless a source property overrides it.")
  endif()
endforeach()
message(STATUS "${TARGET}: ${eigen_units} Eigen units, all with: ${first_flags}")
