# crbm_embed_files(OUTPUT <file.cpp> NAMESPACE <ns> FILES <a.cl> <b.h> ...)
#
# Embeds text files (OpenCL kernel sources) into a C++ source at build time, ArrayFire's bin2cpp
# done in pure CMake. For each input `name.ext` the generated file defines
#   extern const char <ns>::name_ext[];  extern const std::size_t <ns>::name_ext_size;
# and a lookup table <ns>::find(const char* file_name) -> std::string_view.
# The step reruns whenever an input changes.
set(CRBM_EMBED_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/EmbedFilesScript.cmake)

function(crbm_embed_files)
  cmake_parse_arguments(ARG "" "OUTPUT;NAMESPACE" "FILES" ${ARGN})
  add_custom_command(
    OUTPUT ${ARG_OUTPUT}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${ARG_OUTPUT} -DNAMESPACE=${ARG_NAMESPACE}
            "-DFILES=${ARG_FILES}" -P ${CRBM_EMBED_SCRIPT}
    DEPENDS ${ARG_FILES} ${CRBM_EMBED_SCRIPT}
    COMMENT "Embedding ${ARG_NAMESPACE} sources"
    VERBATIM)
endfunction()
