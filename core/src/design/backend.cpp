#include "caustic/design/backend.h"

#include <chrono>
#include <cstdio>

#include "caustic/base/error.h"
#include "caustic/optimize/objective.h"
#include "caustic/optimize/spsa.h"
#include "caustic/render/cpu_renderer.h"

#if defined(CAUSTIC_BACKENDS_HAVE_CUDA)
#include "caustic/cuda_device.h"
#include "caustic/cuda_renderer.h"
#include "caustic/cuda_spsa.h"
#endif

namespace caustic {

Backend parseBackend(const std::string& name, const std::string& where) {
    if (name == "cpu") return Backend::Cpu;
    if (name == "cuda") return Backend::Cuda;
    if (name == "auto") return Backend::Auto;
    throw InputError("", where, "expected cpu, cuda or auto, found '" + name + "'");
}

const char* backendName(Backend b) {
    switch (b) {
        case Backend::Cpu:
            return "cpu";
        case Backend::Cuda:
            return "cuda";
        case Backend::Auto:
        default:
            return "auto";
    }
}

bool cudaBackendBuilt() {
#if defined(CAUSTIC_BACKENDS_HAVE_CUDA)
    return true;
#else
    return false;
#endif
}

bool cudaBackendUsable() {
#if defined(CAUSTIC_BACKENDS_HAVE_CUDA)
    return cudaDeviceAvailable();
#else
    return false;
#endif
}

int cudaDeviceCount() {
#if defined(CAUSTIC_BACKENDS_HAVE_CUDA)
    return queryCudaDevice(0).count;
#else
    return 0;
#endif
}

std::string cudaDeviceDescription() {
#if defined(CAUSTIC_BACKENDS_HAVE_CUDA)
    const CudaDeviceInfo d = queryCudaDevice(0);
    if (d.count == 0) return d.error;
    return d.name + " (" + std::to_string(d.multiprocessors) + " multiprocessors, compute " +
           std::to_string(d.computeMajor) + "." + std::to_string(d.computeMinor) + ", driver " +
           std::to_string(d.driverVersion / 1000) + "." +
           std::to_string(d.driverVersion % 1000 / 10) + ")";
#else
    return "this build has no CUDA backend";
#endif
}

Backend resolveBackend(Backend b, const std::string& where) {
    if (b == Backend::Cpu) return b;
    if (!cudaBackendBuilt()) {
        if (b == Backend::Auto) return Backend::Cpu;
        throw InputError("", where, "expected cpu or auto: this build has no CUDA backend");
    }
    if (cudaBackendUsable()) return Backend::Cuda;
    if (b == Backend::Auto) return Backend::Cpu;
    throw InputError("", where,
                     "expected cpu or auto: no CUDA device (" + cudaDeviceDescription() + ")");
}

std::unique_ptr<Renderer> makeRenderer(const Scene& scene, const SurfaceGrid& grid,
                                       const RenderSettings& settings, Backend backend,
                                       const BackendOptions& options) {
    Backend b = backend;
    // The CUDA renderer runs the paper's model only (physics.h): optional physics picks the CPU.
    const std::vector<std::string> extra = optionalPhysics(scene);
    if (!extra.empty()) {
        if (b == Backend::Cuda)
            throw InputError(scene.path, "/material",
                             "expected --backend cpu or auto: the CUDA renderer does not model " +
                                 extra.front() + " yet");
        b = Backend::Cpu;
    }
    b = resolveBackend(b);
#if defined(CAUSTIC_BACKENDS_HAVE_CUDA)
    if (b == Backend::Cuda) {
        CudaRendererOptions o;
        o.device = options.cudaDevice;
        return std::make_unique<CudaRenderer>(scene, grid, settings, o);
    }
#endif
    (void)b;
    return std::make_unique<CpuRenderer>(scene, grid, settings, options.cpuThreads);
}

double deviceMseSeconds(Renderer& r, const double* heights, int batch, const double* target,
                        double minSeconds) {
#if defined(CAUSTIC_BACKENDS_HAVE_CUDA)
    if (auto* cuda = dynamic_cast<CudaRenderer*>(&r))
        return cuda->timeDeviceMse(heights, batch, target, minSeconds);
#endif
    (void)r;
    (void)heights;
    (void)batch;
    (void)target;
    (void)minSeconds;
    return -1.0;
}

std::string traceLaunchSummary(const Renderer& r, int batch) {
#if defined(CAUSTIC_BACKENDS_HAVE_CUDA)
    if (const auto* cuda = dynamic_cast<const CudaRenderer*>(&r)) {
        const CudaTraceLaunchShape sh = cuda->traceLaunchShape(batch);
        char line[256];
        std::snprintf(line, sizeof line,
                      "tile %d x %lld blocks of %d threads, %d registers (%d B local), %d-px "
                      "window, %d blocks/SM x %d SMs: %.2f waves; %s",
                      sh.tileSamples, sh.blocks, sh.threadsPerBlock, sh.registersPerThread,
                      sh.localBytesPerThread, sh.windowPixels, sh.residentBlocksPerMultiprocessor,
                      sh.multiprocessors, sh.waves,
                      sh.overlapLaunches ? "overlapped launches" : "launches one after another");
        return line;
    }
#endif
    (void)r;
    (void)batch;
    return {};
}

double spsaIterationSeconds(Renderer& r, const std::vector<double>& theta0,
                            const std::vector<double>& target, int q, int iterations) {
    SpsaSettings s = SpsaSettings::paperLoop();
    s.q = q;
    s.iterations = iterations;
    s.reportEvery = iterations;  // timing: no reporting beyond the first iteration's
    // Fixed gains of the size calibration picks for the benchmark scenes: the cost of an
    // iteration does not depend on them.
    const SpsaGains gains{1e5, 1e-2, 0.1 * iterations, s.alpha, s.gamma};
#if defined(CAUSTIC_BACKENDS_HAVE_CUDA)
    if (auto* cuda = dynamic_cast<CudaRenderer*>(&r)) {
        CudaSpsa loop(*cuda, target, s);
        return loop.timeIterations(theta0, gains, iterations, 0.5);
    }
#endif
    Image t(r.scene().receiver.width, r.scene().receiver.height);
    t.pixels = target;
    Objective f(r, t);
    const auto t0 = std::chrono::steady_clock::now();
    const OptimizerResult res = SpsaOptimizer(s).run(f, theta0, gains, {});
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
           res.iterations;
}

}  // namespace caustic
