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

add_library(crbm-backend-opencl MODULE
  cl_common.cpp
  device_select.cpp
  gemm_tuning.cpp
  program_cache.cpp
  opencl_backend.cpp
  plugin.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_kernels.cpp)
target_compile_definitions(crbm-backend-opencl PRIVATE CL_TARGET_OPENCL_VERSION=120
  CL_USE_DEPRECATED_OPENCL_1_2_APIS)
target_compile_options(crbm-backend-opencl PRIVATE ${CRBM_WARNINGS})
target_include_directories(crbm-backend-opencl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(crbm-backend-opencl PRIVATE crbm OpenCL::OpenCL clblast)
set_target_properties(crbm-backend-opencl PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
  INSTALL_RPATH "$ORIGIN")

install(TARGETS crbm-backend-opencl LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
