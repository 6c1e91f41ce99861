// CUDA_CHECK: every CUDA runtime call and every launch goes through it (habit 6). A failure
// throws caustic::CudaError naming the call, the file and line, and CUDA's own message.
#pragma once

#include <cuda_runtime.h>

#include <stdexcept>
#include <string>

namespace caustic {

class CudaError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

namespace detail {
[[noreturn]] inline void cudaFailed(cudaError_t e, const char* what, const char* file, int line) {
    throw CudaError(std::string(file) + ":" + std::to_string(line) + ": " + what +
                    " failed: " + cudaGetErrorName(e) + ": " + cudaGetErrorString(e));
}
}  // namespace detail

}  // namespace caustic

#define CUDA_CHECK(call)                                                          \
    do {                                                                          \
        const cudaError_t caustic_e_ = (call);                                    \
        if (caustic_e_ != cudaSuccess)                                            \
            ::caustic::detail::cudaFailed(caustic_e_, #call, __FILE__, __LINE__); \
    } while (0)

// After a <<<...>>> launch: launch-configuration errors surface here, execution errors at the
// next synchronising call (also checked).
#define CUDA_CHECK_LAUNCH() CUDA_CHECK(cudaGetLastError())
