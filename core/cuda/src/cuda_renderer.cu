#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "caustic/cuda_renderer.h"
#include "caustic/error.h"
#include "caustic/flux_quantum.h"
#include "cuda_check.h"
#include "trace_kernels.cuh"

namespace caustic {

namespace {

constexpr int kFinishBlock = 256;
constexpr int kChunkPixels = 4096;  // fixed per renderer: the MSE sum order never changes

// Large tiles: 2048 samples (256 threads x 8); small tiles: 256 samples (128 threads x 2).
constexpr int kLargeBlock = 256, kLargeK = 8;
constexpr int kSmallBlock = 128, kSmallK = 2;

// The most flux the scene's light could physically send through the aperture, in W: the
// reference of the image's unit (flux_quantum.h).
double referenceFluxW(const Scene& s) {
    const double r =
        s.material.type == MaterialType::Reflective ? std::max(1.0, s.material.reflectance) : 1.0;
    if (s.light.type == LightType::Point) return 4.0 * kPi * s.light.intensityWPerSr * r;
    return s.light.irradianceWPerMm2 * s.surface.aperture.areaMm2() * r;
}

template <typename T>
void deviceAlloc(T** p, std::size_t count) {
    CUDA_CHECK(
        cudaMalloc(reinterpret_cast<void**>(p), std::max<std::size_t>(1, count) * sizeof(T)));
}
template <typename T>
void deviceFree(T*& p) {
    if (p) cudaFree(p);  // in a destructor: nothing to throw to
    p = nullptr;
}

}  // namespace

struct CudaRenderer::Impl {
    Scene scene;
    BSplineGrid grid;
    RenderSettings settings;
    CudaRendererOptions options;
    TraceParams params;
    cudaStream_t stream = nullptr;
    std::string deviceName;
    int multiprocessors = 1;
    int globalExp = 0;
    int maxShift = 0;
    long long pixels = 0;
    int controls = 0;
    int chunks = 1;

    int capacity = 0;  // candidates the buffers hold
    double* dHeights = nullptr;
    unsigned long long* dImage = nullptr;
    unsigned int* dStatus = nullptr;
    unsigned int* dStatusOut = nullptr;
    unsigned int* dCounter = nullptr;
    double* dPartial = nullptr;
    double* dMse = nullptr;
    double* dIrradiance = nullptr;  // sized on demand by render()
    int irradianceCapacity = 0;
    double* dTarget = nullptr;
    double* hHeights = nullptr;  // pinned
    double* hMse = nullptr;      // pinned
    unsigned int* hStatus = nullptr;
    std::vector<double> targetShadow;  // the target last uploaded
    bool targetValid = false;

    ~Impl() {
        if (stream) cudaStreamSynchronize(stream);
        deviceFree(dHeights);
        deviceFree(dImage);
        deviceFree(dStatus);
        deviceFree(dStatusOut);
        deviceFree(dCounter);
        deviceFree(dPartial);
        deviceFree(dMse);
        deviceFree(dIrradiance);
        deviceFree(dTarget);
        if (hHeights) cudaFreeHost(hHeights);
        if (hMse) cudaFreeHost(hMse);
        if (hStatus) cudaFreeHost(hStatus);
        if (stream) cudaStreamDestroy(stream);
    }

    void reserve(int batch) {
        CAUSTIC_CHECK_GE(batch, 1);
        if (batch <= capacity) return;
        CUDA_CHECK(cudaStreamSynchronize(stream));
        const int n = std::max(batch, 2 * capacity);
        deviceFree(dHeights);
        deviceFree(dImage);
        deviceFree(dStatus);
        deviceFree(dStatusOut);
        deviceFree(dCounter);
        deviceFree(dPartial);
        deviceFree(dMse);
        if (hHeights) CUDA_CHECK(cudaFreeHost(hHeights));
        if (hMse) CUDA_CHECK(cudaFreeHost(hMse));
        if (hStatus) CUDA_CHECK(cudaFreeHost(hStatus));
        hHeights = nullptr;
        hMse = nullptr;
        hStatus = nullptr;
        deviceAlloc(&dHeights, std::size_t(n) * controls);
        deviceAlloc(&dImage, std::size_t(n) * pixels);
        deviceAlloc(&dStatus, n);
        deviceAlloc(&dStatusOut, n);
        deviceAlloc(&dCounter, n);
        deviceAlloc(&dPartial, std::size_t(n) * chunks);
        deviceAlloc(&dMse, n);
        CUDA_CHECK(cudaMallocHost(reinterpret_cast<void**>(&hHeights),
                                  std::size_t(n) * controls * sizeof(double)));
        CUDA_CHECK(
            cudaMallocHost(reinterpret_cast<void**>(&hMse), std::size_t(n) * sizeof(double)));
        CUDA_CHECK(
            cudaMallocHost(reinterpret_cast<void**>(&hStatus), std::size_t(n) * sizeof(unsigned)));
        // The kernels keep these zero between evaluations (the finish kernel clears them).
        CUDA_CHECK(cudaMemsetAsync(dImage, 0, std::size_t(n) * pixels * sizeof(unsigned long long),
                                   stream));
        CUDA_CHECK(cudaMemsetAsync(dStatus, 0, std::size_t(n) * sizeof(unsigned), stream));
        CUDA_CHECK(cudaMemsetAsync(dCounter, 0, std::size_t(n) * sizeof(unsigned), stream));
        CUDA_CHECK(cudaStreamSynchronize(stream));
        capacity = n;
    }

    void reserveIrradiance(int batch) {
        if (batch <= irradianceCapacity) return;
        CUDA_CHECK(cudaStreamSynchronize(stream));
        deviceFree(dIrradiance);
        deviceAlloc(&dIrradiance, std::size_t(batch) * pixels);
        irradianceCapacity = batch;
    }

    void setTarget(const double* target) {
        if (targetValid &&
            std::memcmp(targetShadow.data(), target, std::size_t(pixels) * sizeof(double)) == 0)
            return;
        CUDA_CHECK(cudaStreamSynchronize(stream));
        if (!dTarget) deviceAlloc(&dTarget, pixels);
        targetShadow.assign(target, target + pixels);
        CUDA_CHECK(cudaMemcpy(dTarget, target, std::size_t(pixels) * sizeof(double),
                              cudaMemcpyHostToDevice));
        targetValid = true;
    }

    int tileSamplesFor(int batch) const {
        if (options.tileSamples != 0) return options.tileSamples;
        const long long largeTiles =
            static_cast<long long>(batch) * grid.patchCount() *
            ((settings.samplesPerPatch + kLargeBlock * kLargeK - 1) / (kLargeBlock * kLargeK));
        return largeTiles >= 4LL * multiprocessors ? kLargeBlock * kLargeK : kSmallBlock * kSmallK;
    }

    template <int BLOCK, int K>
    void launchTraceSized(const cuda::TraceLaunch& a, int batch) {
        const LightType L = scene.light.type;
        const MaterialType M = scene.material.type;
        const SplatKind S = settings.splat;
        const dim3 gridDim(static_cast<unsigned>(grid.patchCount() * a.tilesPerPatch),
                           static_cast<unsigned>(batch));
        const std::size_t shared = std::size_t(a.windowPixels) * sizeof(unsigned int);
        // Eight specialisations: a feature the scene lacks costs nothing (habit 2).
        auto go = [&](auto kernel) {
            if (shared > 48 * 1024)
                CUDA_CHECK(cudaFuncSetAttribute(kernel, cudaFuncAttributeMaxDynamicSharedMemorySize,
                                                static_cast<int>(shared)));
            kernel<<<gridDim, BLOCK, shared, stream>>>(a);
            CUDA_CHECK_LAUNCH();
        };
        using LT = LightType;
        using MT = MaterialType;
        using ST = SplatKind;
        if (L == LT::Point) {
            if (M == MT::Refractive) {
                if (S == ST::Nearest)
                    go(cuda::traceTiles<LT::Point, MT::Refractive, ST::Nearest, BLOCK, K>);
                else
                    go(cuda::traceTiles<LT::Point, MT::Refractive, ST::Bilinear, BLOCK, K>);
            } else {
                if (S == ST::Nearest)
                    go(cuda::traceTiles<LT::Point, MT::Reflective, ST::Nearest, BLOCK, K>);
                else
                    go(cuda::traceTiles<LT::Point, MT::Reflective, ST::Bilinear, BLOCK, K>);
            }
        } else {
            if (M == MT::Refractive) {
                if (S == ST::Nearest)
                    go(cuda::traceTiles<LT::Directional, MT::Refractive, ST::Nearest, BLOCK, K>);
                else
                    go(cuda::traceTiles<LT::Directional, MT::Refractive, ST::Bilinear, BLOCK, K>);
            } else {
                if (S == ST::Nearest)
                    go(cuda::traceTiles<LT::Directional, MT::Reflective, ST::Nearest, BLOCK, K>);
                else
                    go(cuda::traceTiles<LT::Directional, MT::Reflective, ST::Bilinear, BLOCK, K>);
            }
        }
    }

    // Renders `batch` candidates whose heights are at dHeightsIn and finishes them: mse into
    // mseOut (device, may be null), irradiance into irradianceOut (device, may be null).
    // Enqueued on the stream; no synchronisation.
    void enqueue(const double* dHeightsIn, int batch, const double* target, double* irradianceOut,
                 double* mseOut) {
        CAUSTIC_CHECK_LE(batch, capacity);
        const int tileSamples = tileSamplesFor(batch);
        cuda::TraceLaunch a{};
        a.p = params;
        a.sampler = settings.sampler;
        a.status = dStatus;
        a.pixels = pixels;
        a.controls = controls;
        a.spansX = grid.spansX();
        a.samplesPerPatch = settings.samplesPerPatch;
        a.tilesPerPatch = (settings.samplesPerPatch + tileSamples - 1) / tileSamples;
        a.windowPixels = static_cast<int>(std::min<long long>(options.windowPixels, pixels));
        a.globalExp = globalExp;
        a.maxShift = maxShift;
        // An unbounded patch's splat may take a 1/(4 N P) share of 2^62 units.
        a.unboundedLimit = static_cast<unsigned long long>(
            std::ldexp(1.0, 62) / (4.0 * settings.samplesPerPatch * grid.patchCount()));
        constexpr int kMaxGridY = 65535;
        for (int b0 = 0; b0 < batch; b0 += kMaxGridY) {
            const int nb = std::min(kMaxGridY, batch - b0);
            a.heights = dHeightsIn + std::size_t(b0) * controls;
            a.image = dImage + std::size_t(b0) * pixels;
            a.status = dStatus + b0;
            if (tileSamples == kLargeBlock * kLargeK)
                launchTraceSized<kLargeBlock, kLargeK>(a, nb);
            else
                launchTraceSized<kSmallBlock, kSmallK>(a, nb);

            cuda::FinishLaunch f{};
            f.image = dImage + std::size_t(b0) * pixels;
            f.target = target;
            f.irradiance = irradianceOut ? irradianceOut + std::size_t(b0) * pixels : nullptr;
            f.partial = dPartial + std::size_t(b0) * chunks;
            f.counter = dCounter + b0;
            f.status = dStatus + b0;
            f.statusOut = dStatusOut + b0;
            f.mse = mseOut ? mseOut + b0 : nullptr;
            f.pixels = pixels;
            f.chunkPixels = kChunkPixels;
            f.chunks = chunks;
            f.wattsPerCount = std::ldexp(1.0, -globalExp);
            f.invPixelAreaMm2 = 1.0 / scene.receiver.pixelAreaMm2();
            cuda::finishImages<kFinishBlock>
                <<<dim3(static_cast<unsigned>(chunks), static_cast<unsigned>(nb)), kFinishBlock, 0,
                   stream>>>(f);
            CUDA_CHECK_LAUNCH();
        }
    }

    void uploadHeights(const double* heights, int batch) {
        const std::size_t bytes = std::size_t(batch) * controls * sizeof(double);
        std::memcpy(hHeights, heights, bytes);
        CUDA_CHECK(cudaMemcpyAsync(dHeights, hHeights, bytes, cudaMemcpyHostToDevice, stream));
    }

    // After a synchronous evaluation: the kernels' invariant check.
    void checkStatus(int batch) {
        CUDA_CHECK(cudaMemcpyAsync(hStatus, dStatusOut, std::size_t(batch) * sizeof(unsigned),
                                   cudaMemcpyDeviceToHost, stream));
        CUDA_CHECK(cudaStreamSynchronize(stream));
        for (int b = 0; b < batch; ++b)
            CAUSTIC_CHECK_EQ(hStatus[b] & cuda::kStatusBoundViolated, 0u);
    }
};

CudaRenderer::CudaRenderer(const Scene& scene, const BSplineGrid& grid,
                           const RenderSettings& settings, const CudaRendererOptions& options)
    : impl_(std::make_unique<Impl>()) {
    Impl& m = *impl_;
    m.scene = scene;
    m.grid = grid;
    m.settings = settings;
    m.options = options;
    CAUSTIC_CHECK_GE(settings.samplesPerPatch, 1);
    CAUSTIC_CHECK_EQ(settings.samplesPerPatch, settings.sampler.samplesPerPatch);
    CAUSTIC_CHECK(options.tileSamples == 0 || options.tileSamples == kLargeBlock * kLargeK ||
                  options.tileSamples == kSmallBlock * kSmallK);
    CAUSTIC_CHECK_GE(options.windowPixels, 0);
    m.params = makeTraceParams(scene, grid, settings.samplesPerPatch);
    m.pixels = scene.receiver.pixelCount();
    m.controls = grid.nx * grid.ny;
    m.chunks = static_cast<int>((m.pixels + kChunkPixels - 1) / kChunkPixels);
    m.globalExp = caustic::globalFluxExponent(referenceFluxW(scene));
    m.maxShift = maxPatchShift(grid.patchCount());

    CUDA_CHECK(cudaSetDevice(options.device));
    cudaDeviceProp prop{};
    CUDA_CHECK(cudaGetDeviceProperties(&prop, options.device));
    m.deviceName = prop.name;
    m.multiprocessors = prop.multiProcessorCount;
    CUDA_CHECK(cudaStreamCreateWithFlags(&m.stream, cudaStreamNonBlocking));
    m.reserve(1);
}

CudaRenderer::~CudaRenderer() = default;

const Scene& CudaRenderer::scene() const {
    return impl_->scene;
}
const BSplineGrid& CudaRenderer::grid() const {
    return impl_->grid;
}
const RenderSettings& CudaRenderer::settings() const {
    return impl_->settings;
}
std::string CudaRenderer::deviceName() const {
    return impl_->deviceName;
}
int CudaRenderer::multiprocessors() const {
    return impl_->multiprocessors;
}
int CudaRenderer::globalFluxExponent() const {
    return impl_->globalExp;
}
void* CudaRenderer::stream() const {
    return impl_->stream;
}
const unsigned int* CudaRenderer::statusDevice() const {
    return impl_->dStatusOut;
}

void CudaRenderer::render(const double* heights, int batch, double* irradiance) {
    Impl& m = *impl_;
    CUDA_CHECK(cudaSetDevice(m.options.device));
    m.reserve(batch);
    m.reserveIrradiance(batch);
    m.uploadHeights(heights, batch);
    m.enqueue(m.dHeights, batch, nullptr, m.dIrradiance, nullptr);
    CUDA_CHECK(cudaMemcpyAsync(irradiance, m.dIrradiance,
                               std::size_t(batch) * m.pixels * sizeof(double),
                               cudaMemcpyDeviceToHost, m.stream));
    m.checkStatus(batch);
}

void CudaRenderer::mse(const double* heights, int batch, const double* target, double* mse) {
    Impl& m = *impl_;
    CUDA_CHECK(cudaSetDevice(m.options.device));
    m.reserve(batch);
    m.setTarget(target);
    m.uploadHeights(heights, batch);
    m.enqueue(m.dHeights, batch, m.dTarget, nullptr, m.dMse);
    CUDA_CHECK(cudaMemcpyAsync(m.hMse, m.dMse, std::size_t(batch) * sizeof(double),
                               cudaMemcpyDeviceToHost, m.stream));
    m.checkStatus(batch);
    std::memcpy(mse, m.hMse, std::size_t(batch) * sizeof(double));
}

void CudaRenderer::setTarget(const double* targetHost) {
    impl_->setTarget(targetHost);
}

void CudaRenderer::reserve(int batch) {
    impl_->reserve(batch);
}

void CudaRenderer::enqueueMse(const double* heightsDevice, int batch, double* mseDevice) {
    Impl& m = *impl_;
    CAUSTIC_CHECK(m.targetValid);
    m.enqueue(heightsDevice, batch, m.dTarget, nullptr, mseDevice);
}

double CudaRenderer::timeDeviceMse(const double* heightsHost, int batch, const double* targetHost,
                                   double minSeconds) {
    Impl& m = *impl_;
    CUDA_CHECK(cudaSetDevice(m.options.device));
    m.reserve(batch);
    m.setTarget(targetHost);
    m.uploadHeights(heightsHost, batch);
    CUDA_CHECK(cudaStreamSynchronize(m.stream));

    cudaGraph_t graph = nullptr;
    cudaGraphExec_t exec = nullptr;
    CUDA_CHECK(cudaStreamBeginCapture(m.stream, cudaStreamCaptureModeThreadLocal));
    m.enqueue(m.dHeights, batch, m.dTarget, nullptr, m.dMse);
    CUDA_CHECK(cudaStreamEndCapture(m.stream, &graph));
    CUDA_CHECK(cudaGraphInstantiate(&exec, graph, 0));
    cudaEvent_t start = nullptr, stop = nullptr;
    CUDA_CHECK(cudaEventCreate(&start));
    CUDA_CHECK(cudaEventCreate(&stop));

    auto timeReplays = [&](int reps) {
        CUDA_CHECK(cudaEventRecord(start, m.stream));
        for (int r = 0; r < reps; ++r) CUDA_CHECK(cudaGraphLaunch(exec, m.stream));
        CUDA_CHECK(cudaEventRecord(stop, m.stream));
        CUDA_CHECK(cudaEventSynchronize(stop));
        float ms = 0;
        CUDA_CHECK(cudaEventElapsedTime(&ms, start, stop));
        return 1e-3 * ms / reps;
    };
    timeReplays(3);  // warm-up: module load, first-touch of the buffers
    const double one = timeReplays(3);
    const int reps = static_cast<int>(std::clamp(0.005 / std::max(one, 1e-7), 1.0, 10000.0));
    std::vector<double> samples;
    double total = 0;
    while (samples.size() < 5 || total < minSeconds) {
        samples.push_back(timeReplays(reps));
        total += samples.back() * reps;
        if (samples.size() >= 1000) break;
    }
    std::sort(samples.begin(), samples.end());
    m.checkStatus(batch);
    CUDA_CHECK(cudaEventDestroy(start));
    CUDA_CHECK(cudaEventDestroy(stop));
    CUDA_CHECK(cudaGraphExecDestroy(exec));
    CUDA_CHECK(cudaGraphDestroy(graph));
    return samples[samples.size() / 2];
}

}  // namespace caustic
