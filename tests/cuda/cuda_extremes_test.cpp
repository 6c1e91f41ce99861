// The CUDA renderer at the extremes of tests/core/extremes_test.cpp: a light 1e6 aperture
// widths away (its flux is tiny against 4 pi I), a surface 1e3 aperture widths above the
// origin (the local frame), grazing light, a receiver almost touching the surface. Each
// against the CPU renderer. Skips when no CUDA device is present.
#include <cuda_runtime.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "caustic/cpu_renderer.h"
#include "caustic/cuda_device.h"
#include "caustic/cuda_renderer.h"
#include "cuda_test_util.h"
#include "test_scenes.h"

namespace caustic {
namespace {

using caustic::test::wavy;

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
    EXPECT_NEAR(sb / sa, 1.0, tol);
    EXPECT_LE(test::relativeL2(b, a), tol);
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
