# caustic_core: the engine. Depends on nothing else in this repository and on no image or
# CAD library: Eigen, nlohmann-json and OpenMP only.
add_library(caustic_core
  src/bspline.cpp
  src/scene.cpp
  src/scene_io.cpp
  src/file_util.cpp
  src/cpu_renderer.cpp
  src/flux.cpp
  src/scene_check.cpp
  src/image_ops.cpp
)
add_library(caustic::core ALIAS caustic_core)
target_include_directories(caustic_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(caustic_core
  PUBLIC nlohmann_json::nlohmann_json Eigen3::Eigen OpenMP::OpenMP_CXX Threads::Threads
  PRIVATE caustic_warnings caustic_opt)
# sqrt without errno lets the sample loop vectorise; no other fast-math liberties (NaN and
# Inf must behave).
target_compile_options(caustic_core PRIVATE -fno-math-errno)

if(CAUSTIC_HAVE_CUDA)
  add_subdirectory(cuda)
endif()
