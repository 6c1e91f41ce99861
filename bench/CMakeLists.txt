find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "caustic: Google Benchmark not found; bench/ skipped")
  return()
endif()
add_library(caustic_bench_scenes STATIC bench_scenes.cpp)
target_include_directories(caustic_bench_scenes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(caustic_bench_scenes PUBLIC caustic_core PRIVATE caustic_warnings)

add_executable(caustic_bench bench_render.cpp plain_peer.cpp)
target_link_libraries(caustic_bench PRIVATE caustic_core caustic_bench_scenes benchmark::benchmark caustic_opt)
set_target_properties(caustic_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# CAD export against OpenCASCADE's own mesher (docs/cad-export.md).
if(TARGET caustic_cad)
  add_executable(caustic_cad_bench bench_cad_export.cpp)
  target_link_libraries(caustic_cad_bench PRIVATE caustic_cad caustic_bench_scenes
    benchmark::benchmark caustic_opt TKernel TKMath TKG3d TKBRep TKMesh)
  target_compile_definitions(caustic_cad_bench PRIVATE CAUSTIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(caustic_cad_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()
if(TARGET caustic_cuda)
  target_sources(caustic_bench PRIVATE bench_cuda.cpp)
  target_link_libraries(caustic_bench PRIVATE caustic_cuda caustic_backends)
  # SPSA iterations per second and the reconstruction end to end (no Google Benchmark: whole runs).
  add_executable(caustic_spsa_bench spsa_bench.cpp)
  target_link_libraries(caustic_spsa_bench PRIVATE caustic_cuda caustic_bench_scenes caustic_warnings caustic_opt)
  set_target_properties(caustic_spsa_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()

# The CUDA kernel's window sizes, worked out on the CPU (docs/benchmarks.md).
add_executable(caustic_window_stats window_stats.cpp)
target_link_libraries(caustic_window_stats PRIVATE caustic_core caustic_bench_scenes caustic_warnings
  caustic_opt)
set_target_properties(caustic_window_stats PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# The tolerance study (docs/benchmarks.md, docs/tolerance.md).
if(TARGET caustic_tolerance)
  add_executable(caustic_bench_tolerance bench_tolerance.cpp)
  target_link_libraries(caustic_bench_tolerance PRIVATE caustic_tolerance caustic_backends
    benchmark::benchmark caustic_opt)
  set_target_properties(caustic_bench_tolerance PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()

# The paper's reconstruction experiment without image files (docs/reconstruction.md).
add_executable(caustic_reconstruct reconstruct.cpp)
target_link_libraries(caustic_reconstruct PRIVATE caustic_core caustic_backends caustic_frontend CLI11::CLI11
  caustic_warnings caustic_opt)
set_target_properties(caustic_reconstruct PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# The speed/accuracy measurements of docs/speed-accuracy.md (bench/speed_accuracy.py runs it).
# Without OpenImageIO (GPU machines) the design mode takes --target-surface only.
add_executable(caustic_speed_accuracy speed_accuracy.cpp)
target_link_libraries(caustic_speed_accuracy PRIVATE caustic_backends caustic_warnings caustic_opt)
if(TARGET caustic_imageio)
  target_link_libraries(caustic_speed_accuracy PRIVATE caustic_imageio)
  target_compile_definitions(caustic_speed_accuracy PRIVATE CAUSTIC_SPEED_ACCURACY_IMAGEIO=1)
else()
  target_compile_definitions(caustic_speed_accuracy PRIVATE CAUSTIC_SPEED_ACCURACY_IMAGEIO=0)
endif()
set_target_properties(caustic_speed_accuracy PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# Design time against size (docs/benchmarks.md): one generated letter design per run.
add_executable(caustic_design_bench design_bench.cpp)
target_link_libraries(caustic_design_bench PRIVATE caustic_core caustic_backends CLI11::CLI11
  caustic_warnings caustic_opt)
if(TARGET caustic_cuda)
  target_link_libraries(caustic_design_bench PRIVATE CUDA::cudart_static)
  target_compile_definitions(caustic_design_bench PRIVATE CAUSTIC_DESIGN_BENCH_CUDA=1)
endif()
set_target_properties(caustic_design_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
