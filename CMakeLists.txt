cmake_minimum_required(VERSION 3.24)
project(caustic VERSION 0.1.0 LANGUAGES CXX)

# Each optional dependency is AUTO (use it when found), ON (fail when missing) or OFF.
# The engine (core/), its CUDA backend, the tests of both and the benchmark build with
# Eigen, nlohmann-json, CLI11 and GoogleTest alone; image files and CAD stay at the edges.
set(CAUSTIC_WITH_CUDA AUTO CACHE STRING "CUDA backend (AUTO|ON|OFF)")
set(CAUSTIC_WITH_OPENIMAGEIO AUTO CACHE STRING "image files through OpenImageIO (AUTO|ON|OFF)")
set(CAUSTIC_WITH_CAD AUTO CACHE STRING "STEP/IGES (OpenCASCADE) and meshes (OpenMesh) (AUTO|ON|OFF)")
set(CAUSTIC_WITH_PYTHON AUTO CACHE STRING "Python module through pybind11 (AUTO|ON|OFF)")
set(CAUSTIC_WITH_NLOPT AUTO CACHE STRING "L-BFGS through NLopt (AUTO|ON|OFF)")
set(CAUSTIC_WITH_MPI AUTO CACHE STRING "Open MPI: studies over several processes (AUTO|ON|OFF)")
option(CAUSTIC_BUILD_TESTS "build the GoogleTest suite" ON)
option(CAUSTIC_BUILD_BENCHMARKS "build the Google Benchmark target" ON)
option(CAUSTIC_NATIVE "optimise for the building machine (-march=native)" ON)
set(CAUSTIC_SANITIZE "" CACHE STRING "sanitizers for a checking build, e.g. address,undefined")
option(CAUSTIC_FUZZ "libFuzzer targets of the parsers (tests/fuzz; needs clang)" OFF)
set(CAUSTIC_CUDA_ARCHITECTURES "90-real;90-virtual" CACHE STRING "CUDA architectures (sm_90 + PTX)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "build type" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(CausticOptions)

# --- required dependencies -----------------------------------------------------------------
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)

# --- optional dependencies -----------------------------------------------------------------
caustic_optional(CAUSTIC_WITH_OPENIMAGEIO OpenImageIO CONFIG)
caustic_optional(CAUSTIC_WITH_NLOPT NLopt CONFIG)
caustic_optional(CAUSTIC_WITH_MPI MPI COMPONENTS CXX)
caustic_optional_cad()
caustic_optional_cuda()
caustic_optional_python()

message(STATUS "caustic: CUDA=${CAUSTIC_HAVE_CUDA} OpenImageIO=${CAUSTIC_HAVE_OPENIMAGEIO} "
               "CAD=${CAUSTIC_HAVE_CAD} Python=${CAUSTIC_HAVE_PYTHON} NLopt=${CAUSTIC_HAVE_NLOPT} "
               "MPI=${CAUSTIC_HAVE_MPI}")

add_subdirectory(core)
add_subdirectory(imageio)
if(CAUSTIC_HAVE_CAD)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cad_export/CMakeLists.txt)
    add_subdirectory(cad_export)
  endif()
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tolerance/CMakeLists.txt)
  add_subdirectory(tolerance)
endif()
add_subdirectory(plugin)

if(CAUSTIC_BUILD_TESTS)
  enable_testing()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
    add_subdirectory(tests)
  endif()
endif()
if(CAUSTIC_BUILD_BENCHMARKS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
    add_subdirectory(bench)
  endif()
endif()
