# The core library and the crbm tool must not link OpenCL or CLBlast, directly or through another
# library: only the plugin does (the plugin is loaded at run time: docs/backend.md, "Adding a backend").
foreach(file IN LISTS FILES)
  execute_process(COMMAND ldd "${file}" OUTPUT_VARIABLE deps RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "ldd ${file} failed")
  endif()
  message("${file}:\n${deps}")
  if(deps MATCHES "libOpenCL|libclblast|libpocl")
    message(FATAL_ERROR "${file} links OpenCL or CLBlast")
  endif()
endforeach()
