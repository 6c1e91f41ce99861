// CudaRenderer::jacobianVector and jacobianTransposeVector (renderer.h) on the device:
// derivative_kernels.cuh, with the scene's features as template arguments.
#include <cmath>
#include <cstring>
#include <vector>

#include "derivative_kernels.cuh"
#include "renderer_impl.cuh"

namespace caustic {

namespace {

// The derivative passes' buffers (`tangent`: J v's as well), allocated on first use. Templates,
// so that they take the renderer's private state without naming it.
template <class Impl>
int derivativeTiles(const Impl& m) {
    return (m.settings.samplesPerPatch + cuda::kDerivBlock - 1) / cuda::kDerivBlock;
}

template <class Impl>
void reserveDerivatives(Impl& m, bool tangent) {
    if (!m.dDerivHeights) {
        cuda::deviceAlloc(&m.dDerivHeights, m.controls);
        cuda::deviceAlloc(&m.dDerivControls, m.controls);
        cuda::deviceAlloc(&m.dDerivPixels, m.pixels);
    }
    if (tangent && !m.dDerivCounts) {
        cuda::deviceAlloc(&m.dDerivCounts, m.pixels);
        cuda::deviceAlloc(&m.dDerivMax, 1);
        CUDA_CHECK(cudaMemsetAsync(m.dDerivCounts, 0,
                                   std::size_t(m.pixels) * sizeof(unsigned long long), m.stream));
    }
    if (!tangent && !m.dDerivPartial)
        cuda::deviceAlloc(&m.dDerivPartial,
                          std::size_t(m.grid.patchCount()) * derivativeTiles(m) * 16);
}

template <class Impl>
cuda::DerivativeLaunch derivativeLaunch(const Impl& m) {
    cuda::DerivativeLaunch a{};
    a.p = m.params;
    a.sampler = m.sampler;
    // The table holds the base pattern only; a reseeded one is computed per sample.
    const bool basePattern = m.sampler.shiftU == 0.0f && m.sampler.shiftV == 0.0f;
    a.uv = basePattern ? m.dUv : nullptr;
    a.heights = m.dDerivHeights;
    a.spansX = m.grid.spansX();
    a.samplesPerPatch = m.settings.samplesPerPatch;
    a.tilesPerPatch = derivativeTiles(m);
    return a;
}

template <class Impl, class F>
void withShapeLightAndMaterial(const Impl& m, F&& f) {
    withPatchShape(m.grid.shape(), [&](auto sh) {
        withSceneFeatures(m.scene.light.type, m.scene.material.type, SplatKind::Bilinear,
                          [&](auto l, auto mat, auto) { f(sh, l, mat); });
    });
}

// The window grid of one candidate's parameters (surface.h): what the kernels read.
template <class Impl>
std::vector<double> windowsOf(const Impl& m, const double* params) {
    std::vector<double> w(m.controls);
    expandWindows(m.grid, params, w.data());
    return w;
}

}  // namespace

void CudaRenderer::jacobianVector(const double* heights, const double* v, double* jv) {
    Impl& m = *impl_;
    CAUSTIC_CHECK(differentiable());
    CUDA_CHECK(cudaSetDevice(m.options.device));
    reserveDerivatives(m, true);
    const std::size_t controlBytes = std::size_t(m.controls) * sizeof(double);
    const std::vector<double> hw = windowsOf(m, heights), vw = windowsOf(m, v);
    CUDA_CHECK(cudaMemcpyAsync(m.dDerivHeights, hw.data(), controlBytes, cudaMemcpyHostToDevice,
                               m.stream));
    CUDA_CHECK(cudaMemcpyAsync(m.dDerivControls, vw.data(), controlBytes, cudaMemcpyHostToDevice,
                               m.stream));
    CUDA_CHECK(cudaMemsetAsync(m.dDerivMax, 0, sizeof(unsigned int), m.stream));
    cuda::DerivativeLaunch a = derivativeLaunch(m);
    a.dir = m.dDerivControls;
    a.maxBits = m.dDerivMax;
    a.counts = m.dDerivCounts;
    const dim3 grid(static_cast<unsigned>(m.grid.spansX() * a.tilesPerPatch),
                    static_cast<unsigned>(m.grid.spansY()));
    withShapeLightAndMaterial(m, [&](auto sh, auto l, auto mat) {
        cuda::tangentSamples<decltype(sh)::value, decltype(l)::value, decltype(mat)::value, false>
            <<<grid, cuda::kDerivBlock, 0, m.stream>>>(a);
    });
    CUDA_CHECK_LAUNCH();
    unsigned int bits = 0;
    CUDA_CHECK(cudaMemcpyAsync(&bits, m.dDerivMax, sizeof bits, cudaMemcpyDeviceToHost, m.stream));
    CUDA_CHECK(cudaStreamSynchronize(m.stream));
    float largest;
    std::memcpy(&largest, &bits, sizeof largest);
    const std::size_t bytes = std::size_t(m.pixels) * sizeof(double);
    if (!(largest > 0.0f) || !std::isfinite(largest)) {
        // Nothing moves (or a non-finite derivative, which the sum would carry anyway).
        const double fill = std::isfinite(largest) ? 0.0 : NAN;
        for (long long k = 0; k < m.pixels; ++k) jv[k] = fill;
        return;
    }
    // Every pixel sums at most one contribution per sample, each at most `largest`.
    const double samples = static_cast<double>(m.grid.patchCount()) * m.settings.samplesPerPatch;
    const double unit = static_cast<double>(largest) * samples * std::ldexp(1.0, -62);
    a.invUnit = 1.0 / unit;
    withShapeLightAndMaterial(m, [&](auto sh, auto l, auto mat) {
        cuda::tangentSamples<decltype(sh)::value, decltype(l)::value, decltype(mat)::value, true>
            <<<grid, cuda::kDerivBlock, 0, m.stream>>>(a);
    });
    CUDA_CHECK_LAUNCH();
    const int blocks = static_cast<int>(std::min<long long>((m.pixels + 255) / 256, 65536));
    cuda::tangentImage<<<blocks, 256, 0, m.stream>>>(
        m.dDerivCounts, m.pixels, unit / m.scene.receiver.pixelAreaMm2(), m.dDerivPixels);
    CUDA_CHECK_LAUNCH();
    CUDA_CHECK(cudaMemcpyAsync(jv, m.dDerivPixels, bytes, cudaMemcpyDeviceToHost, m.stream));
    CUDA_CHECK(cudaStreamSynchronize(m.stream));
}

void CudaRenderer::jacobianTransposeVector(const double* heights, const double* w, double* jtw) {
    Impl& m = *impl_;
    CAUSTIC_CHECK(differentiable());
    CUDA_CHECK(cudaSetDevice(m.options.device));
    reserveDerivatives(m, false);
    const std::vector<double> hw = windowsOf(m, heights);
    CUDA_CHECK(cudaMemcpyAsync(m.dDerivHeights, hw.data(), std::size_t(m.controls) * sizeof(double),
                               cudaMemcpyHostToDevice, m.stream));
    CUDA_CHECK(cudaMemcpyAsync(m.dDerivPixels, w, std::size_t(m.pixels) * sizeof(double),
                               cudaMemcpyHostToDevice, m.stream));
    cuda::DerivativeLaunch a = derivativeLaunch(m);
    a.weights = m.dDerivPixels;
    a.partial = m.dDerivPartial;
    const dim3 grid(static_cast<unsigned>(m.grid.spansX() * a.tilesPerPatch),
                    static_cast<unsigned>(m.grid.spansY()));
    withShapeLightAndMaterial(m, [&](auto sh, auto l, auto mat) {
        cuda::adjointSamples<decltype(sh)::value, decltype(l)::value, decltype(mat)::value>
            <<<grid, cuda::kDerivBlock, 0, m.stream>>>(a);
    });
    CUDA_CHECK_LAUNCH();
    cuda::adjointToHeights<<<(m.controls + 127) / 128, 128, 0, m.stream>>>(
        m.dDerivPartial, m.grid.windowNx(), m.grid.windowNy(), m.grid.windowStep(), m.grid.spansX(),
        m.grid.spansY(), a.tilesPerPatch, 1.0 / m.scene.receiver.pixelAreaMm2(), m.dDerivControls);
    CUDA_CHECK_LAUNCH();
    // Onto the parameters from their window grid (a B-spline's is its control grid).
    const bool bspline = m.grid.kind == SurfaceKind::BSpline;
    std::vector<double> onWindows(bspline ? 0 : m.controls);
    CUDA_CHECK(cudaMemcpyAsync(bspline ? jtw : onWindows.data(), m.dDerivControls,
                               std::size_t(m.controls) * sizeof(double), cudaMemcpyDeviceToHost,
                               m.stream));
    CUDA_CHECK(cudaStreamSynchronize(m.stream));
    if (!bspline) foldWindows(m.grid, onWindows.data(), jtw);
}

}  // namespace caustic
