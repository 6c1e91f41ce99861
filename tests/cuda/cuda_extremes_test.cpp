// The CUDA renderer at the extremes of tests/core/extremes_test.cpp: a light 1e6 aperture
// widths away (its flux is tiny against 4 pi I), a surface 1e3 aperture widths above the
// origin (the local frame), grazing light, a receiver almost touching the surface. Each
// against the CPU renderer. Skips when no CUDA device is present.
#include <cuda_runtime.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "caustic/cuda_device.h"
#include "caustic/cuda_renderer.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/render/flux_quantum.h"
#include "caustic/scene/flux.h"
#include "cuda_test_util.h"
#include "test_scenes.h"

namespace caustic {
namespace {

using caustic::test::wavy;

// The most the GPU's image can differ in flux (W) from the exact sum of the very splats the
// CPU adds, by flux_quantum.h's rule: every splat is rounded to the nearest unit of its patch,
// 2^-e W, e from the patch's sample-flux bound (patchQuantum), or of the image where the
// bound is infinite; at most half a unit each, N samples per patch, 4 splats per bilinear
// sample. The bound is loose where a patch's bound is far above its samples' flux (grazing
// light: the bound takes the steepest normal the control differences allow).
template <LightType L, MaterialType M>
double countRoundingBoundW(const Scene& scene, const Surface& s, const RenderSettings& rs) {
    const SurfaceGrid& g = s.grid();
    const int n = rs.samplesPerPatch;
    const TraceParams p = makeTraceParams(scene, g, n);
    const int G = globalFluxExponent(referenceFluxW(scene, g));
    const int maxShift = maxPatchShift(g.patchCount());
    const int splats = rs.splat == SplatKind::Bilinear ? 4 : 1;
    const std::vector<float> h(s.heightsMm().begin(), s.heightsMm().end());
    double total = 0;
    for (int pj = 0; pj < g.spansY(); ++pj)
        for (int pi = 0; pi < g.spansX(); ++pi) {
            const float bound = sampleFluxBoundW<L, M>(p, h.data() + pj * g.nx + pi, g.nx, pi, pj);
            const FluxQuantum q = patchQuantum(bound, n, G, maxShift);
            total += double(n) * splats * 0.5 * std::ldexp(1.0, -q.exponent);
        }
    return total;
}

double countRoundingBoundW(const Scene& scene, const Surface& s, const RenderSettings& rs) {
    const bool point = scene.light.type == LightType::Point;
    const bool mirror = scene.material.type == MaterialType::Reflective;
    if (point)
        return mirror
                   ? countRoundingBoundW<LightType::Point, MaterialType::Reflective>(scene, s, rs)
                   : countRoundingBoundW<LightType::Point, MaterialType::Refractive>(scene, s, rs);
    return mirror
               ? countRoundingBoundW<LightType::Directional, MaterialType::Reflective>(scene, s, rs)
               : countRoundingBoundW<LightType::Directional, MaterialType::Refractive>(scene, s,
                                                                                       rs);
}

// CPU == GPU to `tol` in flux and relative L2, or to the counts' rounding bound where that is
// larger (countRoundingBoundW: the renderer's documented error, not a difference).
void expectParity(const Scene& scene, const Surface& s, double tol) {
    RenderSettings rs = RenderSettings::fromScene(scene.render);
    CpuRenderer cpu(scene, s.grid(), rs);
    CudaRenderer gpu(scene, s.grid(), rs);
    const std::int64_t px = scene.receiver.pixelCount();
    std::vector<double> a(px), b(px);
    cpu.render(s.heightsMm().data(), 1, a.data());
    gpu.render(s.heightsMm().data(), 1, b.data());
    double sa = 0, sb = 0;
    for (std::int64_t i = 0; i < px; ++i) {
        ASSERT_TRUE(std::isfinite(b[i]));
        sa += a[i];
        sb += b[i];
    }
    ASSERT_GT(sa, 0.0);
    // In the images' units (W/mm^2 per pixel); |e|_2 <= |e|_1 <= the flux bound.
    const double roundingIrr = countRoundingBoundW(scene, s, rs) / scene.receiver.pixelAreaMm2();
    double normA = 0;
    for (double v : a) normA += v * v;
    normA = std::sqrt(normA);
    const double fluxTol = std::max(tol, roundingIrr / sa);
    const double l2Tol = std::max(tol, roundingIrr / normA);
    std::printf("parity: flux ratio %.9f (allowed +-%.3g), relative L2 %.3g (allowed %.3g)\n",
                sb / sa, fluxTol, test::relativeL2(b, a), l2Tol);
    EXPECT_NEAR(sb / sa, 1.0, fluxTol);
    EXPECT_LE(test::relativeL2(b, a), l2Tol);
}

TEST(CudaExtremes, FarPointLightKeepsItsFlux) {
    SKIP_WITHOUT_GPU();
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 1e8, -100, 75, 64);
    scene.render.samplesPerPatch = 1024;
    scene.render.splat = SplatKind::Bilinear;
    expectParity(scene, wavy(scene, 0.5, 3), 2e-6);
}

TEST(CudaExtremes, SurfaceFarAboveTheOriginMatchesTheCpu) {
    SKIP_WITHOUT_GPU();
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 200, -100, 75, 64);
    const double dz = 1e5;
    scene.light.positionMm.z += dz;
    scene.receiver.zMm += dz;
    scene.render.samplesPerPatch = 1024;
    scene.render.splat = SplatKind::Bilinear;
    expectParity(scene, wavy(scene, 0.5, 9, dz), 2e-6);
}

TEST(CudaExtremes, GrazingLightAndTouchingReceiverMatchTheCpu) {
    SKIP_WITHOUT_GPU();
    // The mirror sends the beam off 0.1 degrees above the plane: 11.5 m sideways at 20 mm, so
    // the receiver spans 40 m (as in tests/core/extremes_test.cpp).
    Scene grazing =
        test::flatScene(MaterialType::Reflective, LightType::Directional, 10, 8, 0, 20, 2e4, 64);
    const double theta = (90.0 - 0.1) * kPi / 180.0;
    grazing.light.direction = {std::sin(theta), 0, -std::cos(theta)};
    grazing.render.samplesPerPatch = 1024;
    expectParity(grazing, wavy(grazing, 0.01, 4), 2e-6);

    Scene touching = test::flatScene(MaterialType::Refractive, LightType::Directional, 50, 12, 0,
                                     -1e-4, 50, 100);
    touching.render.samplesPerPatch = 1024;
    expectParity(touching, makeInitialSurface(touching.surface), 2e-6);
}

}  // namespace
}  // namespace caustic
