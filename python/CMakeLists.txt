# The Python module: the package crbm (python/crbm/*.py, *.pyi) around the native crbm._crbm,
# assembled in ${PROJECT_BINARY_DIR}/python (PYTHONPATH=<build>/python imports it) and installed
# under ${CRBM_PYTHON_INSTALL_DIR} (Debian's lib/python3/dist-packages). The native module links
# libcrbm through an RPATH relative to itself, so that the library finds its plugin as it does
# for C++ programs. Included from the top level when CRBM_PYTHON resolves to ON.

set(CRBM_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/crbm)
pybind11_add_module(crbm_python MODULE NO_EXTRAS ${PROJECT_SOURCE_DIR}/src/python/module.cpp)
target_link_libraries(crbm_python PRIVATE crbm)
target_compile_options(crbm_python PRIVATE ${CRBM_WARNINGS})
file(RELATIVE_PATH crbm_python_to_lib
  ${CMAKE_INSTALL_PREFIX}/${CRBM_PYTHON_INSTALL_DIR}/crbm ${CMAKE_INSTALL_FULL_LIBDIR})
set_target_properties(crbm_python PROPERTIES
  OUTPUT_NAME _crbm
  LIBRARY_OUTPUT_DIRECTORY ${CRBM_PYTHON_PACKAGE_DIR}
  BUILD_RPATH "$ORIGIN/../../lib"
  INSTALL_RPATH "$ORIGIN/${crbm_python_to_lib}")
if(TARGET crbm-backend-opencl)
  add_dependencies(crbm_python crbm-backend-opencl)  # backend="opencl" needs its plugin
endif()

# The pure-Python files, copied beside the native module whenever they change.
set(crbm_python_files __init__.py __init__.pyi py.typed)
set(crbm_python_copies "")
foreach(f IN LISTS crbm_python_files)
  add_custom_command(OUTPUT ${CRBM_PYTHON_PACKAGE_DIR}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/crbm/${f} ${CRBM_PYTHON_PACKAGE_DIR}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/crbm/${f})
  list(APPEND crbm_python_copies ${CRBM_PYTHON_PACKAGE_DIR}/${f})
endforeach()
add_custom_target(crbm_python_files ALL DEPENDS ${crbm_python_copies})
add_dependencies(crbm_python crbm_python_files)

install(TARGETS crbm_python LIBRARY DESTINATION ${CRBM_PYTHON_INSTALL_DIR}/crbm COMPONENT python)
install(FILES ${crbm_python_copies} DESTINATION ${CRBM_PYTHON_INSTALL_DIR}/crbm COMPONENT python)
