add_executable(caustic
  main.cpp
  cli_common.cpp
  number_checks.cpp
  cmd_render.cpp
  cmd_info.cpp
  cmd_design.cpp
  progress.cpp
  stop_signals.cpp
  cmd_bench.cpp
  ${PROJECT_SOURCE_DIR}/bench/bench_scenes.cpp  # the benchmark configurations, built in code
  cmd_tolerance.cpp
  mpi_ranks.cpp
)
target_link_libraries(caustic PRIVATE caustic_core caustic_backends caustic_imageio caustic_tolerance
  CLI11::CLI11 caustic_warnings)
set_target_properties(caustic PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# Studies over the processes of an MPI launcher (mpi_ranks.h); without MPI, one process.
if(CAUSTIC_HAVE_MPI)
  target_link_libraries(caustic PRIVATE MPI::MPI_CXX)
  set_property(SOURCE mpi_ranks.cpp APPEND PROPERTY COMPILE_DEFINITIONS CAUSTIC_HAVE_MPI=1)
else()
  set_property(SOURCE mpi_ranks.cpp APPEND PROPERTY COMPILE_DEFINITIONS CAUSTIC_HAVE_MPI=0)
endif()

# The design folder `caustic design` writes, shared with the Python module.
target_link_libraries(caustic PRIVATE caustic_frontend)

# `caustic export`: the real command with CAD support, a one-line refusal without.
target_sources(caustic PRIVATE cmd_export.cpp)
if(TARGET caustic_cad)
  target_sources(caustic PRIVATE export_flags.cpp)
  target_link_libraries(caustic PRIVATE caustic_cad)
  target_compile_definitions(caustic PRIVATE CAUSTIC_HAVE_CAD=1)
else()
  target_compile_definitions(caustic PRIVATE CAUSTIC_HAVE_CAD=0)
endif()
target_include_directories(caustic PRIVATE ${PROJECT_SOURCE_DIR}/bench)
