add_executable(caustic
  main.cpp
  cli_common.cpp
  cmd_render.cpp
  cmd_info.cpp
  cmd_design.cpp
  progress.cpp
)
target_link_libraries(caustic PRIVATE caustic_core caustic_imageio CLI11::CLI11 caustic_warnings)
set_target_properties(caustic PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
