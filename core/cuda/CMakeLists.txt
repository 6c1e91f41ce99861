# caustic_cuda: the CUDA backend. Launch and memory code only; the physics comes from the core
# headers (trace.h, sampling.h, bspline.h, flux_quantum.h), compiled here for the device.
# CMake before 3.26 does not know nvcc's C++20 flag (CMake 4 does).
if(NOT DEFINED CMAKE_CUDA20_STANDARD_COMPILE_OPTION)
  set(CMAKE_CUDA20_STANDARD_COMPILE_OPTION "-std=c++20")
  set(CMAKE_CUDA20_EXTENSION_COMPILE_OPTION "-std=c++20")
endif()
add_library(caustic_cuda
  src/cuda_device.cu
  src/cuda_renderer.cu
  src/cuda_spsa.cu
  src/cuda_derivatives.cu
)
add_library(caustic::cuda ALIAS caustic_cuda)
target_include_directories(caustic_cuda PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(caustic_cuda PUBLIC caustic_core PRIVATE CUDA::cudart_static)
# --fmad=false: no contraction of a*b+c into FMA, as on the CPU (-ffp-contract=off), so that
# each sample's arithmetic is the same IEEE operations in the same order on both sides (the
# defaults keep division and square root correctly rounded and denormals). CAUSTIC_EXACT_
# ARITHMETIC=OFF (core/CMakeLists.txt) contracts on both sides, only to measure the cost.
if(CAUSTIC_EXACT_ARITHMETIC)
  set(_caustic_fmad --fmad=false)
else()
  set(_caustic_fmad --fmad=true)
endif()
target_compile_options(caustic_cuda PRIVATE
  $<$<COMPILE_LANGUAGE:CUDA>:${_caustic_fmad} -lineinfo -Xcompiler=-Wall>)
set_target_properties(caustic_cuda PROPERTIES CUDA_RUNTIME_LIBRARY Static)
