// Analytic mirrors and lenses: a paraboloid collimates its focus; a tilted flat refractor
// deflects as Snell's law says; beyond the critical angle nothing gets through.
#include <gtest/gtest.h>

#include <cmath>

#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/optics.h"
#include "test_scenes.h"

namespace caustic {
namespace {

TEST(Mirror, ParaboloidWithLightAtFocusCollimates) {
    const double a = 40, f = 50, zr = 200, half = 50;
    const int res = 50;  // 2 mm pixels
    Scene scene =
        test::flatScene(MaterialType::Reflective, LightType::Point, a, 16, f, zr, half, res);
    scene.material.reflectance = 1.0;
    scene.surface.init.kind = SurfaceInitKind::Paraboloid;
    scene.surface.init.vertexZMm = 0;
    scene.surface.init.focalLengthMm = f;
    const Surface s = makeInitialSurface(scene.surface);
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    const Image img = r.render(s);
    const double px = 2 * half / res;
    int inside = 0, outside = 0;
    double worst = 0;
    for (int row = 0; row < res; ++row)
        for (int col = 0; col < res; ++col) {
            const double cx = -half + (col + 0.5) * px, cy = half - (row + 0.5) * px;
            const bool fullyIn = std::fabs(cx) + px / 2 < a && std::fabs(cy) + px / 2 < a;
            const bool fullyOut = std::fabs(cx) - px / 2 > a || std::fabs(cy) - px / 2 > a;
            if (fullyOut) {
                EXPECT_EQ(img.at(col, row), 0.0) << col << "," << row;
                ++outside;
            } else if (fullyIn) {
                // Closed form: E = I / r^2 with r = f + rho^2 / (4 f) from focus to mirror.
                const double rho2 = cx * cx + cy * cy;
                const double rr = f + rho2 / (4 * f);
                const double expected = scene.light.intensityWPerSr / (rr * rr);
                worst = std::max(worst, std::fabs(img.at(col, row) / expected - 1));
                ++inside;
            }
        }
    EXPECT_GT(inside, 1000);
    EXPECT_GT(outside, 300);
    EXPECT_LT(worst, 0.02) << "largest relative deviation from I/r^2";
}

// A plane z = x tan(alpha) lit straight down; its refracted beam leaves at
// delta = alpha - asin(n1 sin(alpha) / n2) from the vertical, towards +x.
Scene tiltedPlane(double n1, double n2, double zr, double half, int res) {
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Directional, 20, 6, 0, zr, half, res);
    scene.material.iorOutside = n1;
    scene.material.ior = n2;
    scene.light.direction = {0, 0, -1};
    return scene;
}

Surface tiltedSurface(const Scene& scene, double alphaRad) {
    Surface s = makeInitialSurface(scene.surface);
    s.fitFunction([&](double x, double) { return x * std::tan(alphaRad); });
    return s;
}

TEST(Lens, TiltedFlatRefractorDeflectsAsSnellSays) {
    for (double alphaDeg : {5.0, 20.0, 35.0}) {
        const double alpha = alphaDeg * kPi / 180, n1 = 1.0, n2 = 1.5, zr = -60, half = 60;
        const int res = 480;  // 0.25 mm pixels
        const Scene scene = tiltedPlane(n1, n2, zr, half, res);
        const Surface s = tiltedSurface(scene, alpha);
        CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
        const Image img = r.render(s);
        const double delta = alpha - std::asin(n1 * std::sin(alpha) / n2);
        auto landX = [&](double x) { return x + (x * std::tan(alpha) - zr) * std::tan(delta); };
        const double px = 2 * half / res;
        // Lit columns along the middle row.
        int first = -1, last = -1;
        const int row = res / 2;
        for (int col = 0; col < res; ++col)
            if (img.at(col, row) > 0) {
                if (first < 0) first = col;
                last = col;
            }
        ASSERT_GE(first, 0);
        const double x0 = -half + first * px, x1 = -half + (last + 1) * px;
        EXPECT_NEAR(x0, landX(-20), px) << alphaDeg << " deg";
        EXPECT_NEAR(x1, landX(20), px) << alphaDeg << " deg";
        // y is not deflected: the beam keeps the aperture's y extent.
        int top = -1, bottom = -1;
        for (int rr = 0; rr < res; ++rr)
            if (img.at(res / 2 + int(std::round((landX(0) - 0) / px)), rr) > 0) {
                if (top < 0) top = rr;
                bottom = rr;
            }
        EXPECT_NEAR(half - top * px, 20, px);
        EXPECT_NEAR(half - (bottom + 1) * px, -20, px);
    }
}

TEST(Lens, NothingArrivesBeyondTheCriticalAngle) {
    const double n1 = 1.5, n2 = 1.0;  // from glass into air
    const double crit = criticalAngleRad(n1, n2);
    for (double offset : {-0.02, 0.02}) {
        const double alpha = crit + offset;
        const Scene scene = tiltedPlane(n1, n2, -40, 2000, 200);
        const Surface s = tiltedSurface(scene, alpha);
        CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
        const double received = r.render(s).sum() * scene.receiver.pixelAreaMm2();
        const double incident = r.incidentFluxW(s.heightsMm().data());
        EXPECT_GT(incident, 0);
        if (offset < 0) {
            EXPECT_GT(received, 0.5 * incident)
                << "just below the critical angle light gets through";
        } else {
            EXPECT_EQ(received, 0.0) << "beyond the critical angle nothing arrives";
        }
    }
}

}  // namespace
}  // namespace caustic
