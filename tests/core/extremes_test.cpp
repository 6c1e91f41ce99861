// Numerical stability at the extremes: grazing light, total internal reflection, lights and
// receivers almost touching the surface or very far from it, apertures from 1 mm to 10 m,
// heights from 1e-6 to 1e3 aperture widths, control grids from 4 x 4 to 256 x 256, receivers
// from 1 x 1 to 4096 x 4096 pixels. Each case either gives finite images whose flux agrees
// with the closed forms of flux.h (or a scale or frame invariance), or stops with an
// InputError where the scene has no meaningful answer.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "caustic/base/error.h"
#include "caustic/design/design.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/render/scene_check.h"
#include "caustic/scene/flux.h"
#include "test_scenes.h"

namespace caustic {
namespace {

struct Rendered {
    std::vector<double> fluxW;  // per pixel
    double totalW = 0;
    bool finite = true;
};

Rendered renderFlux(const Scene& scene, const Surface& s, int samples = 2048,
                    SplatKind splat = SplatKind::Bilinear) {
    RenderSettings rs;
    rs.sampler = makeSamplerParams(Sampler::Hammersley, samples, 0);
    rs.samplesPerPatch = rs.sampler.samplesPerPatch;
    rs.splat = splat;
    CpuRenderer r(scene, s.grid(), rs);
    Rendered out;
    out.fluxW.resize(scene.receiver.pixelCount());
    r.renderFlux(s.heightsMm().data(), out.fluxW.data());
    for (double f : out.fluxW) {
        out.finite = out.finite && std::isfinite(f) && f >= 0;
        out.totalW += f;
    }
    return out;
}

double incidentW(const Scene& scene, const Surface& s, int samples = 2048) {
    RenderSettings rs;
    rs.sampler = makeSamplerParams(Sampler::Hammersley, samples, 0);
    rs.samplesPerPatch = samples;
    return CpuRenderer(scene, s.grid(), rs).incidentFluxW(s.heightsMm().data());
}

using caustic::test::wavy;

// --- grazing incidence -------------------------------------------------------------------

TEST(Extremes, GrazingDirectionalLightConservesFlux) {
    // 89.9 degrees from the normal: the beam's footprint is 1/cos = 573 times its cross-section.
    for (MaterialType m : {MaterialType::Refractive, MaterialType::Reflective}) {
        // The mirror sends the beam off at 0.1 degrees above the plane: 11.5 m sideways at 20 mm.
        const double zr = m == MaterialType::Refractive ? -20.0 : 20.0;
        const double r = m == MaterialType::Refractive ? 200.0 : 2e4;
        Scene scene = test::flatScene(m, LightType::Directional, 10, 8, 0, zr, r, 64);
        const double theta = (90.0 - 0.1) * kPi / 180.0;
        scene.light.direction = {std::sin(theta), 0, -std::cos(theta)};
        const Surface s = makeInitialSurface(scene.surface);
        const Rendered img = renderFlux(scene, s);
        const double expected = flatApertureFluxW(scene, 0.0) *
                                (m == MaterialType::Reflective ? scene.material.reflectance : 1.0);
        EXPECT_TRUE(img.finite);
        EXPECT_NEAR(img.totalW / expected, 1.0, 1e-4) << int(m);
        EXPECT_NEAR(incidentW(scene, s) / flatApertureFluxW(scene, 0.0), 1.0, 1e-5);
    }
}

TEST(Extremes, GrazingPointLightMatchesTheSolidAngle) {
    // A light 2 mm above the plane and 4 m to the side of a 20 mm aperture: 89.97 degrees.
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 10, 8, 2, -20, 200, 64);
    scene.light.positionMm = {-4000, 0, 2};
    scene.light.intensityWPerSr = 1e6;
    const Surface s = makeInitialSurface(scene.surface);
    const Rendered img = renderFlux(scene, s);
    EXPECT_TRUE(img.finite);
    EXPECT_NEAR(img.totalW / flatApertureFluxW(scene, 0.0), 1.0, 1e-3);
}

TEST(Extremes, LightParallelToTheSurfaceIsAnInputError) {
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Directional, 10, 8, 0, -20, 200, 64);
    scene.light.direction = {1, 0, 0};
    const Surface s = makeInitialSurface(scene.surface);
    const Rendered img = renderFlux(scene, s);
    EXPECT_TRUE(img.finite);
    EXPECT_EQ(img.totalW, 0.0);
    EXPECT_THROW(checkSceneWithSurface(scene, s), InputError);
}

// --- total internal reflection -------------------------------------------------------------

TEST(Extremes, TotalInternalReflectionKeepsTheCriticalCone) {
    // A point light inside glass (n = 1.5) 10 mm under a flat interface to air: only the cone
    // within the critical angle leaves, I * 2 pi (1 - cos theta_c); the rest is dropped.
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 10, -1, 1e5, 256);
    scene.material.ior = 1.0;
    scene.material.iorOutside = 1.5;
    const Surface s = makeInitialSurface(scene.surface);
    const Rendered img = renderFlux(scene, s, 16384);
    const double cosC = std::cos(criticalAngleRad(1.5, 1.0));
    const double expected = scene.light.intensityWPerSr * 2 * kPi * (1 - cosC);
    EXPECT_TRUE(img.finite);
    EXPECT_NEAR(img.totalW / expected, 1.0, 2e-3);
    // Incident flux is unaffected: the whole aperture is lit.
    EXPECT_NEAR(incidentW(scene, s) / flatApertureFluxW(scene, 0.0), 1.0, 1e-4);
}

TEST(Extremes, LightBeyondTheCriticalAngleEverywhereIsAnInputError) {
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Directional, 10, 8, 0, -20, 1e4, 16);
    scene.material.ior = 1.0;
    scene.material.iorOutside = 1.5;
    const double theta = 60.0 * kPi / 180.0;  // > 41.8 degrees
    scene.light.direction = {std::sin(theta), 0, -std::cos(theta)};
    const Surface s = makeInitialSurface(scene.surface);
    const Rendered img = renderFlux(scene, s);
    EXPECT_TRUE(img.finite);
    EXPECT_EQ(img.totalW, 0.0);
    EXPECT_THROW(checkSceneWithSurface(scene, s), InputError);
}

// --- the light almost touching the surface, and very far ---------------------------------------

TEST(Extremes, LightAlmostTouchingTheSurfaceIsAnInputError) {
    // 1e-6 aperture widths above a 100 mm aperture: its footprint (0.1 um) is far below the
    // sample spacing, so no sampling of the patch resolves it.
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 1e-4, -100, 400, 64);
    const Surface s = makeInitialSurface(scene.surface);
    try {
        checkSceneWithSurface(scene, s);
        ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.pointer(), "/light/position");
    }
    const Rendered img = renderFlux(scene, s);  // even so, nothing is NaN or Inf
    EXPECT_TRUE(img.finite);
}

TEST(Extremes, LightJustFarEnoughMatchesTheClosedForm) {
    // At the smallest distance the check lets through, the flux is within 1% of the closed form
    // (the light right above a sample is the worst case: 0.5%).
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 1, -100, 1e4, 64);
    const Surface s = makeInitialSurface(scene.surface);
    const double minDistance = minimumLightDistanceMm(scene, s.grid(), 2048);
    scene.light.positionMm.z = minDistance * 1.0001;
    EXPECT_NO_THROW(checkSceneWithSurface(scene, s));
    EXPECT_NEAR(incidentW(scene, s) / flatApertureFluxW(scene, 0.0), 1.0, 1e-2);
    scene.light.positionMm.z = minDistance * 0.5;
    EXPECT_THROW(checkSceneWithSurface(scene, s), InputError);
}

TEST(Extremes, FarPointLightActsAsADirectionalOne) {
    // 1e6 aperture widths away, I / d^2 = E: the image of a directional light of irradiance E.
    Scene point =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 1e8, -100, 75, 64);
    point.light.intensityWPerSr = 1e16;  // 1 W/mm^2 at 1e8 mm
    Scene dir = point;
    dir.light.type = LightType::Directional;
    dir.light.irradianceWPerMm2 = 1.0;
    const Surface s = wavy(point, 0.5, 3);
    const Rendered a = renderFlux(point, s), b = renderFlux(dir, s);
    EXPECT_TRUE(a.finite);
    EXPECT_NEAR(a.totalW / b.totalW, 1.0, 1e-5);
    EXPECT_LT(test::relativeL2(a.fluxW, b.fluxW), 1e-4);
    const Surface flat = makeInitialSurface(point.surface);
    EXPECT_NEAR(incidentW(point, flat) / flatApertureFluxW(point, 0.0), 1.0, 1e-5);
}

TEST(Extremes, ReferenceFluxBoundsAFarLightWithoutDwarfingIt) {
    // The CUDA renderer's fixed-point unit follows referenceFluxW: for a light 1e6 aperture
    // widths away it must bound the flux through the aperture yet stay within a few orders of
    // it (4 pi I would be 1e13 times too large and round every splat to zero).
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 1e8, -100, 75, 64);
    const Surface s = makeInitialSurface(scene.surface);
    const double through = flatApertureFluxW(scene, 0.0);
    const double ref = referenceFluxW(scene, s.grid());
    EXPECT_GE(ref, through);
    EXPECT_LT(ref, 1e4 * through);
    // Near lights keep 4 pi I.
    scene.light.positionMm.z = 200;
    EXPECT_DOUBLE_EQ(referenceFluxW(scene, s.grid()), 4 * kPi * scene.light.intensityWPerSr);
}

// --- the receiver almost touching the surface, and very far --------------------------------------

TEST(Extremes, ReceiverAlmostTouchingTheSurfaceShowsTheAperture) {
    // 1e-6 aperture widths below a flat refractor: the caustic is the aperture itself,
    // uniformly lit by a directional light.
    // 72 x 72 pixels: 8 x 8 per patch, dyadic cells that hold exactly N/64 Hammersley points.
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Directional, 50, 12, 0, -1e-4, 50, 72);
    const Surface s = makeInitialSurface(scene.surface);
    EXPECT_NO_THROW(checkSceneWithSurface(scene, s));
    const Rendered img = renderFlux(scene, s, 2048, SplatKind::Nearest);
    EXPECT_TRUE(img.finite);
    // A few samples on the aperture's very edge may round outside it.
    EXPECT_NEAR(img.totalW / flatApertureFluxW(scene, 0.0), 1.0, 1e-4);
    const double perPixel = scene.light.irradianceWPerMm2 * scene.receiver.pixelAreaMm2();
    // Up to one of a border pixel's 32 samples may round off the receiver's edge.
    for (double f : img.fluxW) EXPECT_NEAR(f / perPixel, 1.0, 1.0 / 32 + 1e-6);
    // Touching it (the receiver inside the surface's height range) has no answer.
    scene.receiver.zMm = 0;
    EXPECT_THROW(checkSceneWithSurface(scene, s), InputError);
}

TEST(Extremes, FarReceiverConservesFlux) {
    // 1e6 aperture widths below; the receiver is wide enough for the refracted cone.
    for (MaterialType m : {MaterialType::Refractive, MaterialType::Reflective}) {
        const double zr = m == MaterialType::Refractive ? -1e8 : 1e8;
        Scene scene = test::flatScene(m, LightType::Point, 50, 12, 200, zr, 1e8, 64);
        const Surface s = wavy(scene, 0.2, 5);
        const Rendered img = renderFlux(scene, s);
        EXPECT_TRUE(img.finite);
        const double through = incidentW(scene, s) *
                               (m == MaterialType::Reflective ? scene.material.reflectance : 1.0);
        EXPECT_NEAR(img.totalW / through, 1.0, 1e-5) << int(m);
    }
}

// --- apertures from 1 mm to 10 m -------------------------------------------------------------

TEST(Extremes, ApertureScaleDoesNotChangeTheCaustic) {
    // The whole scene scaled by k: the same solid angles, so the same flux in every pixel
    // (irradiance times 1/k^2).
    const Scene base =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 200, -100, 75, 64);
    const Surface s0 = wavy(base, 0.5, 7);
    const Rendered ref = renderFlux(base, s0);
    for (double k : {0.01, 100.0}) {  // 1 mm and 10 m apertures
        Scene sc = test::flatScene(MaterialType::Refractive, LightType::Point, 50 * k, 12, 200 * k,
                                   -100 * k, 75 * k, 64);
        Surface s(sc.surface.aperture, 12, 12, {});
        for (std::size_t i = 0; i < s.heightsMm().size(); ++i)
            s.heightsMm()[i] = s0.heightsMm()[i] * k;
        const Rendered img = renderFlux(sc, s);
        EXPECT_TRUE(img.finite);
        EXPECT_NEAR(img.totalW / ref.totalW, 1.0, 1e-5) << k;
        EXPECT_LT(test::relativeL2(img.fluxW, ref.fluxW), 1e-4) << k;
    }
}

TEST(Extremes, ApertureFarFromTheOriginKeepsItsPrecision) {
    // The same 100 mm scene moved 10 m sideways: the image must not change.
    const Scene base =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 200, -100, 75, 64);
    const Surface s0 = wavy(base, 0.5, 7);
    const Rendered ref = renderFlux(base, s0);
    Scene moved = base;
    const double dx = 1e4, dy = -7e3;
    moved.surface.aperture = {-50 + dx, 50 + dx, -50 + dy, 50 + dy};
    moved.light.positionMm = {dx, dy, 200};
    moved.receiver.x0Mm += dx;
    moved.receiver.x1Mm += dx;
    moved.receiver.y0Mm += dy;
    moved.receiver.y1Mm += dy;
    const Surface s(moved.surface.aperture, 12, 12, s0.heightsMm());
    const Rendered img = renderFlux(moved, s);
    EXPECT_TRUE(img.finite);
    EXPECT_LT(test::relativeL2(img.fluxW, ref.fluxW), 1e-4);
}

// --- heights from 1e-6 to 1e3 aperture widths --------------------------------------------------

TEST(Extremes, HeightReliefFromMicrometresToKilometres) {
    // A paraboloid mirror of sag 1e-6 to 1e3 aperture widths under a directional light. A
    // height field intercepts E * area whatever its shape (|n . D| = hx hy for D = -z); the
    // mirror reflects at most that onto the receiver.
    const double w = 100;
    for (double sagWidths : {1e-6, 1e-3, 1.0, 1e3}) {
        Scene scene = test::flatScene(MaterialType::Reflective, LightType::Directional, w / 2, 12,
                                      0, 0, 1e7, 64);
        const double sag = sagWidths * w;
        scene.surface.init.kind = SurfaceInitKind::Paraboloid;
        scene.surface.init.focalLengthMm = (w / 2) * (w / 2) / (4 * sag);  // sag at the edge
        scene.surface.init.vertexZMm = 0;
        scene.receiver.zMm = 4 * sag + 10 * w;
        const Surface s = makeInitialSurface(scene.surface);
        EXPECT_NEAR(incidentW(scene, s) / flatApertureFluxW(scene, 0.0), 1.0, 1e-5) << sagWidths;
        const Rendered img = renderFlux(scene, s);
        EXPECT_TRUE(img.finite) << sagWidths;
        EXPECT_GT(img.totalW, 0.0) << sagWidths;
        EXPECT_LE(img.totalW, flatApertureFluxW(scene, 0.0) * scene.material.reflectance * 1.0001);
        if (sagWidths <= 1e-3) {  // nearly flat: everything lands on this large receiver
            EXPECT_NEAR(img.totalW / (flatApertureFluxW(scene, 0.0) * scene.material.reflectance),
                        1.0, 1e-5);
        }
    }
}

TEST(Extremes, SurfaceFarAboveTheOriginKeepsItsPrecision) {
    // The water scene lifted by 1e3 aperture widths (100 m), light and receiver with it: the
    // float arithmetic runs in a frame near the surface, so the image does not change.
    const Scene base =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 200, -100, 75, 64);
    const Surface s0 = wavy(base, 0.5, 9);
    const Rendered ref = renderFlux(base, s0);
    const double dz = 1e5;
    Scene lifted = base;
    lifted.light.positionMm.z += dz;
    lifted.receiver.zMm += dz;
    std::vector<double> h = s0.heightsMm();
    for (double& z : h) z += dz;
    const Surface s(lifted.surface.aperture, 12, 12, h);
    const Rendered img = renderFlux(lifted, s);
    EXPECT_TRUE(img.finite);
    EXPECT_NEAR(img.totalW / ref.totalW, 1.0, 1e-6);
    EXPECT_LT(test::relativeL2(img.fluxW, ref.fluxW), 1e-4);
}

// --- control grids from 4 x 4 to 256 x 256 -------------------------------------------------------

TEST(Extremes, ControlGridsFrom4To256ConserveFlux) {
    for (int n : {4, 256}) {
        Scene scene =
            test::flatScene(MaterialType::Refractive, LightType::Point, 40, n, 60, -80, 400, 128);
        const Surface s = makeInitialSurface(scene.surface);
        const int samples = n == 4 ? 65536 : 64;  // about 4 million samples either way
        const Rendered img = renderFlux(scene, s, samples);
        EXPECT_TRUE(img.finite);
        EXPECT_NEAR(img.totalW / flatApertureFluxW(scene, 0.0), 1.0, 1e-3) << n;
    }
}

TEST(Extremes, ControlGridDoesNotChangeAParaboloidsCaustic) {
    // A paraboloid is reproduced exactly on any grid: 4 x 4 and 256 x 256 cast the same
    // caustic up to sampling error.
    std::vector<double> ref;
    for (int n : {4, 256}) {
        Scene scene =
            test::flatScene(MaterialType::Reflective, LightType::Point, 40, n, 60, 150, 200, 32);
        scene.surface.init.kind = SurfaceInitKind::Paraboloid;
        scene.surface.init.focalLengthMm = 200;
        const Surface s = makeInitialSurface(scene.surface);
        const Rendered img = renderFlux(scene, s, n == 4 ? 65536 : 64);
        EXPECT_TRUE(img.finite);
        if (ref.empty())
            ref = img.fluxW;
        else
            EXPECT_LT(test::relativeL2(img.fluxW, ref), 2e-2);
    }
}

// --- receivers from 1 x 1 to 4096 x 4096 pixels
// ---------------------------------------------------

TEST(Extremes, ReceiversFromOnePixelTo4096SquaredConserveFlux) {
    // The bilinear tent hangs over the border of a 1 x 1 receiver wherever a hit is off its
    // centre (docs/scene-format.md: that share is lost), so the one-pixel receiver is checked
    // with the nearest splat; 4096 x 4096 with both.
    for (int res : {1, 4096}) {
        Scene scene =
            test::flatScene(MaterialType::Refractive, LightType::Point, 40, 4, 60, -80, 400, res);
        const Surface s = makeInitialSurface(scene.surface);
        for (SplatKind splat : {SplatKind::Nearest, SplatKind::Bilinear}) {
            if (res == 1 && splat == SplatKind::Bilinear) continue;
            const Rendered img = renderFlux(scene, s, 65536, splat);
            EXPECT_TRUE(img.finite);
            EXPECT_NEAR(img.totalW / flatApertureFluxW(scene, 0.0), 1.0, 1e-3) << res;
        }
    }
}

// --- targets: all zero, one bright pixel
// ------------------------------------------------------------

TEST(Extremes, AllZeroTargetIsAnInputError) {
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 8, 200, -100, 75, 32);
    const Surface s = wavy(scene, 0.5, 1);
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    DesignConfig config;
    config.spsa.iterations = 2;
    Image zero(32, 32, 0.0);
    EXPECT_THROW(runDesign(scene, s, zero, r, config, {}), InputError);
    Image nan(32, 32, 1.0);
    nan.at(3, 4) = NAN;
    EXPECT_THROW(runDesign(scene, s, nan, r, config, {}), InputError);
}

TEST(Extremes, SingleBrightPixelTargetGivesFiniteDesign) {
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 8, 200, -100, 75, 32);
    scene.render.samplesPerPatch = 256;
    scene.render.splat = SplatKind::Bilinear;
    const Surface s = makeInitialSurface(scene.surface);
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    DesignConfig config;
    config.spsa.iterations = 20;
    config.spsa.reportEvery = 5;
    Image target(32, 32, 0.0);
    target.at(16, 16) = 1.0;
    const DesignOutcome out = runDesign(scene, s, target, r, config, {});
    EXPECT_TRUE(std::isfinite(out.initialMse));
    EXPECT_TRUE(std::isfinite(out.result.bestMse));
    EXPECT_LE(out.result.bestMse, out.initialMse);
    for (double h : out.best.heightsMm()) EXPECT_TRUE(std::isfinite(h));
    // The target carries all the starting flux in one pixel.
    EXPECT_NEAR(out.target.at(16, 16) * scene.receiver.pixelAreaMm2() / out.targetFluxW, 1.0,
                1e-12);
}

}  // namespace
}  // namespace caustic
