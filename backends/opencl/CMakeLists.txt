# The OpenCL backend plugin: a MODULE library that libcrbm dlopen()s at run time. Only this
# target links libOpenCL and CLBlast.
find_package(OpenCL REQUIRED)
find_package(CLBlast REQUIRED CONFIG)

set(CRBM_KERNEL_FILES
  ${PROJECT_SOURCE_DIR}/cl/philox.h
  ${PROJECT_SOURCE_DIR}/cl/elementwise.cl
  ${PROJECT_SOURCE_DIR}/cl/random.cl
  ${PROJECT_SOURCE_DIR}/cl/reduce.cl
  ${PROJECT_SOURCE_DIR}/cl/gather.cl
  ${PROJECT_SOURCE_DIR}/cl/gemm.cl
  ${PROJECT_SOURCE_DIR}/cl/gibbs.cl)
crbm_embed_files(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/embedded_kernels.cpp
  NAMESPACE crbm::kernels FILES ${CRBM_KERNEL_FILES})

# The OpenCL error helpers and the program cache, an internal target that the plugin and the
# OpenCL tests (which make a build fail on purpose) both link.
add_library(crbm_opencl_common STATIC cl_common.cpp program_cache.cpp)
target_compile_definitions(crbm_opencl_common PUBLIC CL_TARGET_OPENCL_VERSION=120
  CL_USE_DEPRECATED_OPENCL_1_2_APIS)
target_compile_options(crbm_opencl_common PRIVATE ${CRBM_WARNINGS})
target_include_directories(crbm_opencl_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(crbm_opencl_common PUBLIC crbm OpenCL::OpenCL)
set_target_properties(crbm_opencl_common PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(crbm-backend-opencl MODULE
  device_select.cpp
  gemm_tuning.cpp
  opencl_backend.cpp
  plugin.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_kernels.cpp)
target_compile_options(crbm-backend-opencl PRIVATE ${CRBM_WARNINGS})
target_link_libraries(crbm-backend-opencl PRIVATE crbm_opencl_common crbm OpenCL::OpenCL clblast)
set_target_properties(crbm-backend-opencl PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
  INSTALL_RPATH "$ORIGIN")

install(TARGETS crbm-backend-opencl LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
