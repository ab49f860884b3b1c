# libcrbm, layer by layer: every source of the library is listed here. Each layer is an OBJECT
# library that may use only the layers below it (cmake/Layers.cmake: its sources see only those
# layers' headers, and a link-time guard refuses a call up the order); libcrbm is made of all of
# them. docs/architecture.md draws the order.
set(CRBM_LAYER_HEADER_DIRS ${PROJECT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/include)
include(${PROJECT_SOURCE_DIR}/cmake/Layers.cmake)
# base: errors, logging (internal: not installed), files, text lists, host-side sequences; nothing
# of devices.
crbm_layer(base
  HEADERS crbm/export.hpp crbm/error.hpp crbm/log.hpp crbm/files.hpp crbm/text.hpp
          crbm/host_sequence.hpp crbm/version.hpp
  SOURCES base/error.cpp base/log.cpp base/files.cpp)
# core: tensors, the backend interface and registry, random numbers, the CPU backend, device data.
crbm_layer(core USES base
  HEADERS crbm/tensor.hpp crbm/rng.hpp crbm/backend.hpp crbm/instrumentation.hpp crbm/registry.hpp
          crbm/impl/backend_impl.hpp crbm/impl/plugin.hpp
          crbm/opencl.hpp crbm/sequence_data.hpp
  SOURCES core/backend.cpp core/environment.cpp core/registry.cpp core/tensor.cpp
          core/sequence_data.cpp ${PROJECT_SOURCE_DIR}/backends/cpu/cpu_backend.cpp
  PRIVATE_INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/src/core ${PROJECT_SOURCE_DIR}/backends ${PROJECT_SOURCE_DIR}/cl
                       ${CRBM_CBLAS_INCLUDE_DIR})
# models: the RBM family and the factory.
crbm_layer(models USES core
  HEADERS crbm/model.hpp crbm/conditional_rbm.hpp crbm/factored_conditional_rbm.hpp crbm/conditional_dbn.hpp
          crbm/model_factory.hpp crbm/fcrbm.hpp crbm/dbn.hpp
  SOURCES models/model.cpp models/conditional_rbm.cpp models/factored_conditional_rbm.cpp models/conditional_dbn.cpp
          models/model_factory.cpp)
# training and generation, side by side: neither uses the other.
crbm_layer(training USES models HEADERS crbm/training.hpp crbm/autoregression.hpp
  SOURCES training/trainer.cpp training/autoregression.cpp)
crbm_layer(generation USES models HEADERS crbm/generation.hpp
  SOURCES generation/sampler.cpp generation/generator.cpp)
# motion: BVH, skeletons, features, datasets, the viewer; host-side, so it sees base alone.
crbm_layer(motion USES base
  HEADERS crbm/motion/bvh.hpp crbm/motion/dataset.hpp crbm/motion/feature_files.hpp
          crbm/motion/features.hpp crbm/motion/kinematics.hpp crbm/motion/synthetic_gait.hpp
          crbm/motion/viewer.hpp crbm/motion/motion_stream.hpp crbm/motion/foot_cleanup.hpp
          crbm/motion/training_data.hpp
  SOURCES motion/bvh.cpp motion/kinematics.cpp motion/features.cpp
          motion/dataset.cpp motion/synthetic_gait.cpp motion/viewer.cpp
          motion/feature_files.cpp motion/motion_stream.cpp
          motion/foot_cleanup.cpp motion/training_data.cpp)
# evaluation and io, side by side, over everything below.
crbm_layer(evaluation USES motion training generation HEADERS crbm/evaluation.hpp crbm/motion_quality.hpp
  SOURCES evaluation/evaluation.cpp evaluation/prediction.cpp evaluation/comparison.cpp
          evaluation/motion_quality.cpp evaluation/quality_page.cpp evaluation/reports.cpp)
crbm_layer(io USES motion training generation HEADERS crbm/io.hpp crbm/model_file.hpp
  SOURCES io/safetensors.cpp io/checkpoint.cpp io/model_file.cpp)
# workflow: what every front end does end to end (a training run to a model file's contents).
crbm_layer(workflow USES evaluation io HEADERS crbm/workflow.hpp crbm/crbm.hpp SOURCES workflow/training_run.cpp
  workflow/training_settings.cpp)
# The C API: a front end, like the command line and the Python module, over the whole library.
crbm_layer(c_api USES workflow HEADERS crbm/crbm.h SOURCES c_api/c_api.cpp)
crbm_check_layer_headers(${PROJECT_SOURCE_DIR}/include)
set(CRBM_LAYER_LIST base core models training generation motion evaluation io workflow c_api)

# The CPU backend's threads, an internal target that libcrbm and their tests (test_core) share.
add_library(crbm_worker_pool OBJECT ${PROJECT_SOURCE_DIR}/backends/cpu/worker_pool.cpp)
target_include_directories(crbm_worker_pool PUBLIC ${PROJECT_SOURCE_DIR}/backends
  PRIVATE ${CRBM_LAYER_HEADER_DIRS})
target_compile_options(crbm_worker_pool PRIVATE ${CRBM_WARNINGS})
target_compile_definitions(crbm_worker_pool PRIVATE CRBM_BUILDING_LIBRARY)
target_link_libraries(crbm_worker_pool PUBLIC Threads::Threads)

add_library(crbm SHARED $<TARGET_OBJECTS:crbm_worker_pool>)
foreach(layer IN LISTS CRBM_LAYER_LIST)
  target_sources(crbm PRIVATE $<TARGET_OBJECTS:crbm_${layer}>)
  target_compile_options(crbm_${layer} PRIVATE ${CRBM_WARNINGS})
  target_compile_definitions(crbm_${layer} PRIVATE CRBM_BUILDING_LIBRARY)
endforeach()
list(TRANSFORM CRBM_LAYER_LIST PREPEND crbm_ OUTPUT_VARIABLE CRBM_LAYER_TARGETS)
add_library(crbm::crbm ALIAS crbm)
target_include_directories(crbm
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Every unit of libcrbm gets the same instruction set (CRBM_ISA_OPTIONS): the CPU backend's Eigen,
# the least-squares fit's and motion_quality.cpp's alike. Never give one Eigen unit -m flags of
# its own: the guard fails.
crbm_use_eigen(crbm UNITS_FROM ${CRBM_LAYER_TARGETS})
crbm_check_layers(crbm ${CRBM_LAYER_LIST})
# The CPU backend's loops over random draws vectorize only when sqrt need not set errno (its
# arguments are never negative there; the result is the same IEEE square root).
set_source_files_properties(${PROJECT_SOURCE_DIR}/backends/cpu/cpu_backend.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
target_compile_definitions(crbm_core PRIVATE
  CRBM_INSTALL_LIBDIR="${CMAKE_INSTALL_FULL_LIBDIR}"
  $<$<NOT:$<BOOL:${CRBM_BUILD_OPENCL}>>:CRBM_NO_OPENCL_PLUGIN>)
if(CRBM_WITH_XSMM)
  target_compile_definitions(crbm_core PRIVATE CRBM_WITH_XSMM)
  target_include_directories(crbm_core SYSTEM PRIVATE ${CRBM_LIBXSMM_INCLUDE_DIRS})
  target_link_libraries(crbm PRIVATE PkgConfig::CRBM_LIBXSMM)
endif()
target_link_libraries(crbm_io PRIVATE nlohmann_json::nlohmann_json)
target_link_libraries(crbm_motion PRIVATE nlohmann_json::nlohmann_json PkgConfig::MATIO ZLIB::ZLIB)
target_link_libraries(crbm PRIVATE BLAS::BLAS nlohmann_json::nlohmann_json
  PkgConfig::MATIO ZLIB::ZLIB ${CMAKE_DL_LIBS}
  Threads::Threads)
set_target_properties(crbm PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
