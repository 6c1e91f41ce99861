// Build-wide macros shared by the CPU code and the CUDA kernels.
#pragma once

#if defined(__CUDACC__)
#define CAUSTIC_CPU_GPU __host__ __device__
#define CAUSTIC_GPU_ONLY __device__
#else
#define CAUSTIC_CPU_GPU
#endif

#if defined(__CUDA_ARCH__)
#define CAUSTIC_IS_GPU_CODE 1
#else
#define CAUSTIC_IS_GPU_CODE 0
#endif

namespace caustic {

// Millimetres are the only length unit of the engine; flux is in watts, intensity in W/sr,
// irradiance in W/mm^2. Names carry the unit where a reader could ask (habit 4).
inline constexpr double kPi = 3.14159265358979323846;

}  // namespace caustic
