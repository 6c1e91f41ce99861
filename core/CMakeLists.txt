# caustic_core: the engine. Depends on nothing else in this repository and on no image or
# CAD library: Eigen, nlohmann-json and OpenMP only.
add_library(caustic_core
  src/surface.cpp
  src/scene.cpp
  src/scene_io.cpp
  src/file_util.cpp
  src/npy.cpp
  src/json_file.cpp
  src/checkpoint.cpp
  src/evaluation_tape.cpp
  src/cpu_renderer.cpp
  src/cpu_derivatives.cpp
  src/flux.cpp
  src/scene_check.cpp
  src/image_ops.cpp
  src/python_runner.cpp
  src/objective.cpp
  src/image_fit.cpp
  src/least_squares.cpp
  src/gauss_newton.cpp
  src/subspace.cpp
  src/lbfgs.cpp
  src/spsa.cpp
  src/annealing.cpp
  src/geometry_error.cpp
  src/design.cpp
  src/design_sampling.cpp
  src/design_gradient.cpp
  src/multires.cpp
  src/preconditioner.cpp
  src/renderer.cpp
)
add_library(caustic::core ALIAS caustic_core)
target_include_directories(caustic_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(caustic_core
  PUBLIC nlohmann_json::nlohmann_json Eigen3::Eigen OpenMP::OpenMP_CXX Threads::Threads
         caustic_opt
  PRIVATE caustic_warnings)
# L-BFGS (lbfgs.h) from NLopt when the build has it.
if(CAUSTIC_HAVE_NLOPT)
  target_link_libraries(caustic_core PRIVATE NLopt::nlopt)
  set_property(SOURCE src/lbfgs.cpp APPEND PROPERTY COMPILE_DEFINITIONS CAUSTIC_HAVE_NLOPT=1)
else()
  set_property(SOURCE src/lbfgs.cpp APPEND PROPERTY COMPILE_DEFINITIONS CAUSTIC_HAVE_NLOPT=0)
endif()
# Where the project's Python scripts (plots, reports) and their interpreter are.
find_program(CAUSTIC_PYTHON_EXECUTABLE NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT CAUSTIC_PYTHON_EXECUTABLE)
  find_program(CAUSTIC_PYTHON_EXECUTABLE NAMES python3)
endif()
set_source_files_properties(src/python_runner.cpp PROPERTIES COMPILE_DEFINITIONS
  "CAUSTIC_PYTHON_DEFAULT=\"${CAUSTIC_PYTHON_EXECUTABLE}\";CAUSTIC_DATA_DEFAULT=\"${PROJECT_SOURCE_DIR}\"")

if(CAUSTIC_HAVE_CUDA AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cuda/CMakeLists.txt)
  add_subdirectory(cuda)
endif()
# Eigen's AVX-512 paths trip GCC 12's -Wmaybe-uninitialized inside the compiler's own
# intrinsics headers.
set_source_files_properties(src/preconditioner.cpp src/renderer.cpp PROPERTIES COMPILE_OPTIONS
  $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

# caustic_backends: the renderer factory (backend.h). Apart from caustic_core so that the core
# itself never depends on CUDA; links the CUDA backend when it is built.
add_library(caustic_backends src/backend.cpp)
target_link_libraries(caustic_backends PUBLIC caustic_core PRIVATE caustic_warnings)
if(TARGET caustic_cuda)
  target_link_libraries(caustic_backends PRIVATE caustic_cuda)
  target_compile_definitions(caustic_backends PRIVATE CAUSTIC_BACKENDS_HAVE_CUDA=1)
endif()
