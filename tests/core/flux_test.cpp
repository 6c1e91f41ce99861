// Flux conservation: a flat refractor or mirror sends all the flux through the aperture onto
// a large enough receiver, and that flux has a closed form.
#include "caustic/scene/flux.h"

#include <gtest/gtest.h>

#include <cmath>

#include "caustic/render/cpu_renderer.h"
#include "test_scenes.h"

namespace caustic {
namespace {

double receiverFluxW(const Scene& scene, SplatKind splat) {
    const Surface s = makeInitialSurface(scene.surface);
    RenderSettings rs = RenderSettings::fromScene(scene.render);
    rs.splat = splat;
    CpuRenderer r(scene, s.grid(), rs);
    return r.render(s).sum() * scene.receiver.pixelAreaMm2();
}

struct Case {
    MaterialType material;
    LightType light;
};

class FluxConservation : public ::testing::TestWithParam<Case> {};

TEST_P(FluxConservation, ReceiverTotalEqualsApertureFlux) {
    const Case c = GetParam();
    // Receiver below for a refractor, above the light for a mirror (the light does not occlude).
    const double zr = c.material == MaterialType::Refractive ? -80.0 : 150.0;
    Scene scene = test::flatScene(c.material, c.light, 40, 12, 60, zr, 400, 256);
    if (c.light == LightType::Directional)
        scene.light.direction = normalize(Vec3d{0.3, -0.2, -1.0});
    const double expected =
        flatApertureFluxW(scene, 0.0) *
        (c.material == MaterialType::Reflective ? scene.material.reflectance : 1.0);
    for (SplatKind splat : {SplatKind::Nearest, SplatKind::Bilinear}) {
        const double got = receiverFluxW(scene, splat);
        EXPECT_NEAR(got / expected, 1.0, 1e-3) << "splat " << int(splat);
    }
    // The analytic value itself: a point light right above a square's centre sees it under
    // 4 atan(a^2 / (h sqrt(2a^2 + h^2))).
    if (c.light == LightType::Point) {
        const double a = 40, h = 60;
        EXPECT_NEAR(
            flatApertureFluxW(scene, 0.0),
            scene.light.intensityWPerSr * 4 * std::atan(a * a / (h * std::sqrt(2 * a * a + h * h))),
            1e-9);
    }
}

INSTANTIATE_TEST_SUITE_P(Core, FluxConservation,
                         ::testing::Values(Case{MaterialType::Refractive, LightType::Point},
                                           Case{MaterialType::Refractive, LightType::Directional},
                                           Case{MaterialType::Reflective, LightType::Point},
                                           Case{MaterialType::Reflective, LightType::Directional}));

TEST(Flux, IncidentFluxMatchesTheClosedForm) {
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 25, 8, 30, -50, 300, 64);
    scene.light.positionMm = {7, -4, 30};  // off-centre
    const Surface s = makeInitialSurface(scene.surface);
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    EXPECT_NEAR(r.incidentFluxW(s.heightsMm().data()) / flatApertureFluxW(scene, 0.0), 1.0, 1e-4);
}

}  // namespace
}  // namespace caustic
