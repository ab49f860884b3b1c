# cmake -DTARGET=<name> -DLAYERS=<a>|<b>|... -DOBJECTS_<a>=<obj>|... -DBELOW_<a>=<layer>|...
#       -DNM=<nm> -P CheckLayers.cmake
cmake_policy(VERSION 3.25)
# Fails when an object of one layer refers to a crbm symbol (namespace crbm: functions, vtables,
# statics) that is defined, with a strong definition, only in a layer that is neither that layer
# nor one below it. Weak definitions (inline functions, templates) are every user's own copy and
# prove nothing. Layers.cmake says why the layers are checked.
if(NOT NM)
  message(FATAL_ERROR "${TARGET}: the layer check needs nm (binutils)")
endif()
string(REPLACE "|" ";" layers "${LAYERS}")
# Pass 1: who defines what (one nm per object; its undefined symbols are kept for pass 2).
set(index 0)
foreach(layer IN LISTS layers)
  string(REPLACE "|" ";" objects "${OBJECTS_${layer}}")
  foreach(object IN LISTS objects)
    execute_process(COMMAND "${NM}" "${object}" OUTPUT_VARIABLE symbols
      RESULT_VARIABLE rc ERROR_VARIABLE nm_error)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "${TARGET}: ${NM} failed on ${object}: ${nm_error}")
    endif()
    # Itanium mangling writes the namespace crbm as "4crbm".
    string(REGEX MATCHALL " [TDBR] _Z[A-Za-z0-9_.$]*4crbm[A-Za-z0-9_.$]*" defined "${symbols}")
    foreach(entry IN LISTS defined)
      string(SUBSTRING "${entry}" 3 -1 symbol)
      set("def_${symbol}" "${layer}")
    endforeach()
    string(REGEX MATCHALL "U _Z[A-Za-z0-9_.$]*4crbm[A-Za-z0-9_.$]*" "used_${index}" "${symbols}")
    math(EXPR index "${index} + 1")
  endforeach()
endforeach()
# Pass 2: every layer's undefined crbm symbols must come from itself or a layer below.
set(problems "")
set(index 0)
foreach(layer IN LISTS layers)
  string(REPLACE "|" ";" below "${BELOW_${layer}}")
  string(REPLACE "|" ";" objects "${OBJECTS_${layer}}")
  foreach(object IN LISTS objects)
    set(used "${used_${index}}")
    math(EXPR index "${index} + 1")
    foreach(entry IN LISTS used)
      string(SUBSTRING "${entry}" 2 -1 symbol)
      if(NOT DEFINED "def_${symbol}")
        continue()
      endif()
      set(owner "${def_${symbol}}")
      if(owner STREQUAL layer OR owner IN_LIST below)
        continue()
      endif()
      get_filename_component(name "${object}" NAME)
      execute_process(COMMAND c++filt "${symbol}" OUTPUT_VARIABLE readable OUTPUT_STRIP_TRAILING_WHITESPACE
        RESULT_VARIABLE filt_rc)
      if(NOT filt_rc EQUAL 0 OR readable STREQUAL "")
        set(readable "${symbol}")
      endif()
      string(APPEND problems "  ${layer}: ${name} uses ${readable}, defined in layer ${owner}\n")
    endforeach()
  endforeach()
endforeach()
if(problems)
  message(FATAL_ERROR "${TARGET}: a layer calls a layer it may not use:\n${problems}"
    "Each layer may use only the layers below it (docs/architecture.md): move the code to "
    "the layer it belongs to, or pass what it needs in from above.")
endif()
list(LENGTH layers count)
message(STATUS "${TARGET}: ${count} layers, no call up the order")
