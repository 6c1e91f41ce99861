// A refractor as a plate of glass (physics.h's slab): the designed surface on top, a flat
// bottom face, air (or another index) below. Against the closed forms of a parallel plate,
// which the single interface of the paper's model would miss; off, the paper's model exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/flux.h"
#include "caustic/scene/physics.h"
#include "caustic/scene/scene_io.h"
#include "test_scenes.h"

namespace caustic {
namespace {

using test::renderFlux;
using test::total;
using test::wavy;

// A flat 40 mm square at z = 0 on a plate `thicknessMm` thick, under a directional light at
// thetaDeg from the normal and phiDeg round it; the receiver zr covers [-r, r]^2 at 1 mm pixels.
Scene plate(double thetaDeg, double phiDeg, double thicknessMm, double zr, double r) {
    Scene s = test::flatScene(MaterialType::Refractive, LightType::Directional, 20, 7, 0, zr, r,
                              static_cast<int>(2 * r));
    const double t = thetaDeg * kPi / 180, f = phiDeg * kPi / 180;
    s.light.direction = {std::sin(t) * std::cos(f), std::sin(t) * std::sin(f), -std::cos(t)};
    s.material.slab = true;
    s.material.slabBottomZMm = -thicknessMm;
    return s;
}

// Where sample (u, v) of patch (pi, pj) of the scene's flat start lands on the receiver, in mm
// (x, y), traced in float as the renderer traces it.
Vec3d landing(const Scene& scene, int pi, int pj, float u, float v) {
    const Surface s = makeInitialSurface(scene.surface);
    const TraceParams p = makeTraceParams(scene, s.grid(), 1);
    const PhysicsParams x = makePhysicsParams(scene, s.grid());
    SpanPoly<float> span;
    makeSpanPoly(s.heightsMm().data() + pj * s.nx() + pi, s.nx(), p.zFrameMm, span);
    float pathMm;
    const Hit h = traceSamplePhysics<LightType::Directional, MaterialType::Refractive, false, true>(
        p, x, span, pi, pj, u, v, PhysicsRandom{0, 0, 0, 0}, pathMm);
    EXPECT_GT(h.fluxW, 0.0f);
    const Receiver& r = scene.receiver;
    return {r.x0Mm + h.fx / p.pixelsPerMmU, r.y1Mm - h.fy / p.pixelsPerMmV, r.zMm};
}

TEST(Slab, ParallelPlateShiftsTheBeamByTheTextbookAmount) {
    // A plate of thickness t shifts a ray sideways by t sin(theta - theta') / cos(theta'),
    // theta' the angle inside, and lets it leave along its incoming direction.
    const double theta = 35 * kPi / 180, phi = 30 * kPi / 180, t = 12, n = 1.5;
    const Scene near = plate(35, 30, t, -100, 160), far = plate(35, 30, t, -150, 160);
    const int pi = 1, pj = 2;
    const float u = 0.3f, v = 0.7f;
    // The sample's point on the surface (z = 0), as illuminatePoly places it.
    const SurfaceGrid g = makeInitialSurface(near.surface).grid();
    const Vec3d P{g.x0Mm + (pi + u) * g.hxMm, g.y0Mm + (pj + v) * g.hyMm, 0};
    const Vec3d D = near.light.direction;
    const double thetaIn = std::asin(std::sin(theta) / n);
    const double shift = t * std::sin(theta - thetaIn) / std::cos(thetaIn);
    // On a horizontal receiver the shift is shift / cos(theta), back along the beam's azimuth.
    const Vec3d along{std::cos(phi), std::sin(phi), 0};
    for (const Scene* sc : {&near, &far}) {
        const double depth = -sc->receiver.zMm;
        const Vec3d straight = P + (depth / std::cos(theta)) * D;
        const Vec3d expected = straight - (shift / std::cos(theta)) * along;
        const Vec3d got = landing(*sc, pi, pj, u, v);
        EXPECT_NEAR(got.x, expected.x, 1e-4) << depth;
        EXPECT_NEAR(got.y, expected.y, 1e-4) << depth;
    }
    // Leaving along the incoming direction: 50 mm further down, D's 50 / cos(theta) further on.
    const Vec3d a = landing(near, pi, pj, u, v), b = landing(far, pi, pj, u, v);
    EXPECT_NEAR(b.x - a.x, 50 / std::cos(theta) * D.x, 1e-4);
    EXPECT_NEAR(b.y - a.y, 50 / std::cos(theta) * D.y, 1e-4);
}

TEST(Slab, LeavesIntoTheIndexBelowBySnellsLaw) {
    // Glass on water: whatever the glass, the ray below obeys n_light sin(theta) = n_below
    // sin(theta_below) (the plate's faces are parallel), and the plate shifts it on the way.
    const double theta = 40 * kPi / 180, t = 10, n = 1.5, nBelow = 1.33;
    Scene near = plate(40, 0, t, -100, 160), far = plate(40, 0, t, -150, 160);
    near.material.iorBelow = far.material.iorBelow = nBelow;
    const double thetaBelow = std::asin(std::sin(theta) / nBelow);
    const Vec3d a = landing(near, 2, 1, 0.5f, 0.5f), b = landing(far, 2, 1, 0.5f, 0.5f);
    EXPECT_NEAR(b.x - a.x, 50 * std::tan(thetaBelow), 1e-4);
    EXPECT_NEAR(b.y - a.y, 0, 1e-4);
    // From the surface point: t tan(theta') in the glass, the rest of the depth in the water.
    const SurfaceGrid g = makeInitialSurface(near.surface).grid();
    const double x = g.x0Mm + 2.5 * g.hxMm;
    const double thetaIn = std::asin(std::sin(theta) / n);
    EXPECT_NEAR(a.x, x + t * std::tan(thetaIn) + (100 - t) * std::tan(thetaBelow), 1e-4);
}

TEST(Slab, AllTheFluxThatEntersReachesTheReceiver) {
    // No Fresnel, no absorption: a wavy plate 15 mm thick under a point light loses nothing
    // on a receiver wide enough for its caustic. And the plate's second face does move the
    // light: the image differs from the single interface's.
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 200, -100, 150, 150);
    scene.material.slab = true;
    scene.material.slabBottomZMm = -15;
    const Surface s = wavy(scene, 0.5, 3);
    RenderSettings rs;
    rs.sampler = makeSamplerParams(Sampler::Hammersley, 1024, 0);
    rs.samplesPerPatch = 1024;
    CpuRenderer r(scene, s.grid(), rs);
    const Image img = r.render(s);
    const double landed = img.sum() * scene.receiver.pixelAreaMm2();
    const double entered = r.incidentFluxW(s.heightsMm().data());
    EXPECT_NEAR(landed / entered, 1.0, 1e-6);
    Scene single = scene;
    single.material.slab = false;
    EXPECT_GT(test::relativeL2(renderFlux(single, s), renderFlux(scene, s)), 0.1);
}

TEST(Slab, FresnelAtBothFacesTransmitsTheClosedForm) {
    // Through the two parallel faces of a plate, (1 - R)^2: R the same at either face (the
    // angles inside are the same, and R is symmetric in the two directions).
    for (const double deg : {0.0, 60.0}) {
        Scene scene = plate(deg, 0, 20, -60, 160);
        scene.material.fresnel = true;
        const Surface s = makeInitialSurface(scene.surface);
        const double ti = deg * kPi / 180;
        const double r = fresnelReflectance(std::cos(ti), 1 / 1.5);
        const double through = flatApertureFluxW(scene, 0.0);
        EXPECT_NEAR(total(renderFlux(scene, s)) / through, (1 - r) * (1 - r), 1e-5) << deg;
    }
}

TEST(Slab, AbsorptionActsInTheGlassOnly) {
    // At 40 degrees the path in a 20 mm plate is 20 / cos(theta') mm; the air below, 80 mm
    // more to the receiver, absorbs nothing (the single interface would absorb over 100 mm).
    const double alpha = 0.01, t = 20;
    Scene scene = plate(40, 0, t, -100, 160);
    scene.material.absorptionPerMm = alpha;
    const Surface s = makeInitialSurface(scene.surface);
    const double tt = std::asin(std::sin(40 * kPi / 180) / 1.5);
    const double expected = std::exp(-alpha * t / std::cos(tt));  // 0.79
    EXPECT_NEAR(total(renderFlux(scene, s)) / flatApertureFluxW(scene, 0.0), expected, 1e-5);
}

TEST(Slab, TotalInternalReflectionAtTheBottomDropsTheSample) {
    // A plate of index 2.4 (critical angle 24.6 degrees) whose top rises at 45 degrees, lit
    // straight down: inside, the rays run 27.9 degrees from the vertical, and the bottom face
    // reflects them all. At 26.6 degrees (slope 0.5) they run at 15.8 and all of them leave.
    // A single interface lets the steep one's light through: the bottom face drops it.
    for (const double slope : {1.0, 0.5}) {
        Scene scene = test::flatScene(MaterialType::Refractive, LightType::Directional, 10, 6, 0,
                                      -100, 400, 80);
        scene.material.ior = 2.4;
        scene.material.slab = true;
        scene.material.slabBottomZMm = -40;
        Surface s = makeInitialSurface(scene.surface);
        s.fitFunction([&](double x, double) { return slope * x; });
        RenderSettings rs;
        rs.sampler = makeSamplerParams(Sampler::Hammersley, 256, 0);
        rs.samplesPerPatch = 256;
        CpuRenderer r(scene, s.grid(), rs);
        const double entered = r.incidentFluxW(s.heightsMm().data());
        ASSERT_GT(entered, 0);
        const double landed = total(renderFlux(scene, s, 256));
        Scene single = scene;
        single.material.slab = false;
        EXPECT_NEAR(total(renderFlux(single, s, 256)) / entered, 1.0, 1e-6) << slope;
        if (slope == 1.0)
            EXPECT_EQ(landed, 0.0);
        else
            EXPECT_NEAR(landed / entered, 1.0, 1e-6);
    }
}

TEST(Slab, WithoutTheKeyTheSceneIsThePapersModelBitForBit) {
    // The key absent: no optional physics, and the render is the paper's sample function's,
    // accumulated as the renderer documents it (cpu_renderer.h: per chunk of patches in order,
    // the chunks added in order), to the bit.
    const nlohmann::json j = nlohmann::json::parse(R"({
      "version": 1,
      "light": {"type": "point", "position": [0, 0, 1000], "intensity": 1000},
      "surface": {"type": "bspline", "aperture": {"x": [-60, 60], "y": [-60, 60]},
                  "control_points": [10, 10]},
      "material": {"type": "refractive", "ior": 1.5},
      "receiver": {"z": -700, "x": [-120, 120], "y": [-120, 120], "resolution": [48, 48]},
      "render": {"samples_per_patch": 256}
    })");
    const Scene scene = parseScene(j, "glass.json").scene;
    EXPECT_FALSE(scene.material.slab);
    EXPECT_TRUE(optionalPhysics(scene).empty());
    const Surface s = wavy(scene, 1.0, 8);
    EXPECT_FALSE(makePhysicsParams(scene, s.grid()).any());
    const std::vector<double> image = renderFlux(scene, s, 256, SplatKind::Nearest);

    const SurfaceGrid& g = s.grid();
    const TraceParams p = makeTraceParams(scene, g, 256);
    const SamplerParams sampler = makeSamplerParams(Sampler::Hammersley, 256, 0);
    const int patches = g.patchCount(), w = scene.receiver.width, h = scene.receiver.height;
    const int chunks = CpuRenderer::chunkCountFor(patches, scene.receiver.pixelCount());
    std::vector<double> expected(image.size(), 0.0);
    for (int c = 0; c < chunks; ++c) {
        std::vector<double> buf(image.size(), 0.0);
        for (int patch = patches * c / chunks; patch < patches * (c + 1) / chunks; ++patch) {
            const int pi = patch % g.spansX(), pj = patch / g.spansX();
            SpanPoly<float> span;
            makeSpanPoly(s.heightsMm().data() + pj * g.nx + pi, g.nx, p.zFrameMm, span);
            for (int i = 0; i < 256; ++i) {
                const SamplePoint sp = samplePoint(sampler, patch, i);
                const Hit hit = tracePolySample<LightType::Point, MaterialType::Refractive>(
                    p, span, pi, pj, sp.u, sp.v);
                splat<SplatKind::Nearest>(hit, w, h, [&](int k, float f) { buf[k] += f; });
            }
        }
        for (std::size_t k = 0; k < buf.size(); ++k) expected[k] += buf[k];
    }
    ASSERT_GT(total(expected), 0.0);
    EXPECT_EQ(image, expected);
}

}  // namespace
}  // namespace caustic
