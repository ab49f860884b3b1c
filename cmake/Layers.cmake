# The library's layers, enforced: each layer is an OBJECT library that sees only its own public
# headers and those of the layers it uses, and a guard at link time refuses a call up the order.
#
#   crbm_layer(<name> [USES <layer>...] [HEADERS <crbm/x.hpp>...] SOURCES <file>...
#              [PRIVATE_INCLUDE_DIRS <dir>...])
#     makes the OBJECT library crbm_<name>. Its sources are compiled against a folder of links,
#     ${CMAKE_BINARY_DIR}/layers/<name>/include, holding its HEADERS and those of every layer it
#     USES (and so on down), found under CRBM_LAYER_HEADER_DIRS. Including a header of a layer
#     above, or of one beside it, fails to compile: "crbm/training.hpp: No such file".
#
#   crbm_check_layers(<target> <layer>...)
#     before <target> links (PRE_LINK), reads the symbols of every layer's objects (nm) and stops
#     the build when one layer uses a crbm symbol that only a layer it does not use defines: a
#     forward declaration cannot hide a call up the order either.
#
#   crbm_check_layer_headers(<dir>)
#     at configure time, fails when a header (*.hpp, *.h) under <dir> belongs to no layer.

set(CRBM_LAYERS_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/CheckLayers.cmake)
set_property(GLOBAL PROPERTY CRBM_LAYER_NAMES "")

function(crbm_layer name)
  cmake_parse_arguments(L "" "" "USES;HEADERS;SOURCES;PRIVATE_INCLUDE_DIRS" ${ARGN})
  set(visible ${L_HEADERS})
  set(below "")
  foreach(used IN LISTS L_USES)
    get_property(known GLOBAL PROPERTY CRBM_LAYER_NAMES)
    if(NOT used IN_LIST known)
      message(FATAL_ERROR "crbm_layer(${name}): USES ${used}, which is not a layer defined before it")
    endif()
    get_property(headers GLOBAL PROPERTY CRBM_LAYER_${used}_HEADERS)
    get_property(under GLOBAL PROPERTY CRBM_LAYER_${used}_BELOW)
    list(APPEND visible ${headers})
    list(APPEND below ${used} ${under})
  endforeach()
  list(REMOVE_DUPLICATES visible)
  list(REMOVE_DUPLICATES below)
  set_property(GLOBAL APPEND PROPERTY CRBM_LAYER_NAMES ${name})
  set_property(GLOBAL PROPERTY CRBM_LAYER_${name}_HEADERS ${visible})
  set_property(GLOBAL PROPERTY CRBM_LAYER_${name}_OWN_HEADERS ${L_HEADERS})
  set_property(GLOBAL PROPERTY CRBM_LAYER_${name}_BELOW ${below})

  set(stage ${CMAKE_BINARY_DIR}/layers/${name}/include)
  file(REMOVE_RECURSE ${stage})
  foreach(header IN LISTS visible)
    set(found "")
    foreach(dir IN LISTS CRBM_LAYER_HEADER_DIRS)
      if(EXISTS ${dir}/${header})
        set(found ${dir}/${header})
        break()
      endif()
    endforeach()
    if(NOT found)
      message(FATAL_ERROR "crbm_layer(${name}): header ${header} is in none of: ${CRBM_LAYER_HEADER_DIRS}")
    endif()
    get_filename_component(parent ${stage}/${header} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    file(CREATE_LINK ${found} ${stage}/${header} SYMBOLIC)
  endforeach()
  add_library(crbm_${name} OBJECT ${L_SOURCES})
  target_include_directories(crbm_${name} PRIVATE ${stage} ${L_PRIVATE_INCLUDE_DIRS})
  set_target_properties(crbm_${name} PROPERTIES EXPORT_COMPILE_COMMANDS ON)
endfunction()

function(crbm_check_layers target)
  set(args "")
  foreach(layer IN LISTS ARGN)
    get_property(below GLOBAL PROPERTY CRBM_LAYER_${layer}_BELOW)
    list(JOIN below "|" below)
    list(APPEND args "-DOBJECTS_${layer}=$<JOIN:$<TARGET_OBJECTS:crbm_${layer}>,|>" "-DBELOW_${layer}=${below}")
  endforeach()
  list(JOIN ARGN "|" layers)
  add_custom_command(TARGET ${target} PRE_LINK
    COMMAND ${CMAKE_COMMAND} "-DTARGET=${target}" "-DLAYERS=${layers}" ${args} "-DNM=${CMAKE_NM}"
            -P ${CRBM_LAYERS_SCRIPT}
    COMMENT "Checking that no layer of ${target} calls a layer above it"
    VERBATIM)
endfunction()

function(crbm_check_layer_headers dir)
  set(owned "")
  get_property(names GLOBAL PROPERTY CRBM_LAYER_NAMES)
  foreach(layer IN LISTS names)
    get_property(own GLOBAL PROPERTY CRBM_LAYER_${layer}_OWN_HEADERS)
    list(APPEND owned ${own})
  endforeach()
  file(GLOB_RECURSE headers RELATIVE ${dir} ${dir}/*.hpp ${dir}/*.h)
  foreach(header IN LISTS headers)
    if(NOT header IN_LIST owned)
      message(FATAL_ERROR "${dir}/${header} belongs to no layer: add it to the HEADERS of its "
        "crbm_layer() in CMakeLists.txt")
    endif()
  endforeach()
endfunction()
