// The renderer factory every command uses: the CPU renderer (cpu_renderer.h) or the CUDA one
// (core/cuda), chosen by name. Implemented in the caustic_backends library, so that
// caustic_core itself never depends on CUDA.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "caustic/render/renderer.h"

namespace caustic {

enum class Backend { Cpu, Cuda, Auto };

// "cpu", "cuda" or "auto"; anything else is an InputError at `where` (e.g. "--backend").
Backend parseBackend(const std::string& name, const std::string& where = "--backend");
const char* backendName(Backend b);

// Whether this build has the CUDA backend; whether it also finds a device now.
bool cudaBackendBuilt();
bool cudaBackendUsable();
// "NVIDIA H100 80GB HBM3 (132 multiprocessors, compute 9.0, driver 13.0)", or why there is
// no device ("this build has no CUDA backend", "cudaErrorNoDevice: ...").
std::string cudaDeviceDescription();
// The CUDA devices this build can use now (0 without the backend or a device).
int cudaDeviceCount();

// Auto becomes Cuda when a device is usable, else Cpu. Cuda without a build or a device is an
// InputError at `where`.
Backend resolveBackend(Backend b, const std::string& where = "--backend");

struct BackendOptions {
    int cpuThreads = 0;  // 0: all cores
    int cudaDevice = 0;
};

std::unique_ptr<Renderer> makeRenderer(const Scene& scene, const SurfaceGrid& grid,
                                       const RenderSettings& settings, Backend backend,
                                       const BackendOptions& options = {});

// Device-side seconds per batch of mse evaluations (CudaRenderer::timeDeviceMse) when the
// renderer runs on a device; a negative number for the CPU renderer.
double deviceMseSeconds(Renderer& r, const double* heights, int batch, const double* target,
                        double minSeconds);

// How the renderer's trace launch for `batch` candidates fills the device, in one line ("tile
// 256 x 1296 blocks of 128 threads, 55 registers (0 B local), 4096-px window, 9 blocks/SM x 132
// SMs: 1.09 waves; overlapped launches"); empty for the CPU renderer.
std::string traceLaunchSummary(const Renderer& r, int batch);

// Seconds per SPSA iteration (q gradient estimates: 2q evaluations and the update) from the
// heights `theta0` against `target`: on a device the device-side loop (CudaSpsa, no host round
// trip, timed with events), on the CPU the host loop (SpsaOptimizer) timed by the wall clock.
double spsaIterationSeconds(Renderer& r, const std::vector<double>& theta0,
                            const std::vector<double>& target, int q, int iterations);

}  // namespace caustic
