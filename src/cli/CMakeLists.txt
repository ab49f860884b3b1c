# The crbm command-line tool: one file per subcommand; they parse, call the library and print.
add_executable(crbm_cli main.cpp common.cpp model_setup.cpp
  info_command.cpp backends_command.cpp data_commands.cpp
  train_command.cpp generate_command.cpp predict_command.cpp
  demo_command.cpp evaluate_command.cpp view_command.cpp
  compare_command.cpp bench_commands.cpp)
set_target_properties(crbm_cli PROPERTIES OUTPUT_NAME crbm)
target_compile_options(crbm_cli PRIVATE ${CRBM_WARNINGS})
target_link_libraries(crbm_cli PRIVATE crbm)
target_link_libraries(crbm_cli PRIVATE CLI11::CLI11)
if(TARGET crbm-backend-opencl)
  add_dependencies(crbm_cli crbm-backend-opencl)  # `crbm` is useless without its plugin
endif()
