// The oriented receiver plane (scene.h's Receiver, trace.h's receiverHit): the z plane given
// as an oriented plane renders the same bits, a flipped or shifted frame the same image, a
// large tilted plane catches all the flux, and a flat mirror under a point light lights a
// tilted plane as its mirror image source does, E = I cos(theta) / d^2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/flux.h"
#include "test_scenes.h"

namespace caustic {
namespace {

std::vector<double> renderOf(const Scene& scene, const Surface& s) {
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    return r.render(s).pixels;
}

double sum(const std::vector<double>& v) {
    double t = 0;
    for (double x : v) t += x;
    return t;
}

// A scene of each light and material with a caustic that is not flat, on a z receiver.
Scene sceneFor(LightType light, MaterialType material, SplatKind splat) {
    const bool mirror = material == MaterialType::Reflective;
    Scene s = test::flatScene(material, light, 30, 9, 120, mirror ? 60 : -60, mirror ? 60 : 45, 48);
    if (light == LightType::Directional) s.light.direction = normalize(Vec3d{0.2, -0.1, -1});
    s.render.samplesPerPatch = 512;
    s.render.splat = splat;
    return s;
}

struct Combo {
    LightType light;
    MaterialType material;
    SplatKind splat;
};
std::vector<Combo> combos() {
    std::vector<Combo> c;
    for (LightType l : {LightType::Point, LightType::Directional})
        for (MaterialType m : {MaterialType::Refractive, MaterialType::Reflective})
            for (SplatKind k : {SplatKind::Nearest, SplatKind::Bilinear}) c.push_back({l, m, k});
    return c;
}

TEST(Receiver, ZPlaneAsAnOrientedPlaneRendersTheSameBits) {
    // The plane z = zr given by origin (0, 0, zr), normal +z and u = +x: the same parameters
    // reach the samples, and the zero components of the axes add nothing.
    for (const Combo& c : combos()) {
        const Scene z = sceneFor(c.light, c.material, c.splat);
        Scene o = z;
        o.receiver.oriented = true;
        o.receiver.plane.originMm = {0, 0, z.receiver.zMm};
        o.receiver.zMm = 12345;  // unused by an oriented plane
        const Surface s = test::wavy(z, 0.5, 3);
        const std::vector<double> a = renderOf(z, s), b = renderOf(o, s);
        ASSERT_GT(sum(a), 0);
        EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0)
            << int(c.light) << int(c.material) << int(c.splat);
    }
}

TEST(Receiver, ShiftedOriginAndFlippedNormalGiveTheSameImage) {
    // The same plane with its origin moved within it (the ranges moved back), and seen from
    // its other side (normal -z, so v = -y: the image upside down): the same image to float
    // rounding of the hit positions (bilinear splat: continuous in them).
    for (LightType l : {LightType::Point, LightType::Directional})
        for (MaterialType m : {MaterialType::Refractive, MaterialType::Reflective}) {
            const Scene z = sceneFor(l, m, SplatKind::Bilinear);
            const Receiver& rz = z.receiver;
            const Surface s = test::wavy(z, 0.5, 3);
            const std::vector<double> ref = renderOf(z, s);

            Scene shifted = z;
            Receiver& rs = shifted.receiver;
            rs.oriented = true;
            rs.plane.originMm = {13.25, -7.5, rz.zMm};
            rs.x0Mm = rz.x0Mm - 13.25;
            rs.x1Mm = rz.x1Mm - 13.25;
            rs.y0Mm = rz.y0Mm + 7.5;
            rs.y1Mm = rz.y1Mm + 7.5;
            EXPECT_LT(test::relativeL2(renderOf(shifted, s), ref), 1e-5);

            Scene flipped = z;
            Receiver& rf = flipped.receiver;
            rf.oriented = true;
            rf.plane = {{0, 0, rz.zMm}, {0, 0, -1}, {1, 0, 0}, {0, -1, 0}};
            rf.y0Mm = -rz.y1Mm;
            rf.y1Mm = -rz.y0Mm;
            const std::vector<double> f = renderOf(flipped, s);
            std::vector<double> unflipped(f.size());
            const int w = rz.width, h = rz.height;
            for (int row = 0; row < h; ++row)
                for (int col = 0; col < w; ++col)
                    unflipped[std::size_t(row) * w + col] = f[std::size_t(h - 1 - row) * w + col];
            EXPECT_LT(test::relativeL2(unflipped, ref), 1e-5);
        }
}

TEST(Receiver, LargeTiltedPlaneCatchesAllTheFlux) {
    // A flat mirror under a point light and a flat refractor under a directional one, onto
    // a plane tilted by 40 degrees that every ray meets: the receiver holds the flux through
    // the aperture (closed form), and the very same total as a z plane that catches it all.
    struct Case {
        MaterialType material;
        LightType light;
        double zPlane;  // a z receiver that catches everything
    };
    for (const Case& c : {Case{MaterialType::Reflective, LightType::Point, 150},
                          Case{MaterialType::Refractive, LightType::Directional, -100}}) {
        Scene z = test::flatScene(c.material, c.light, 40, 12, 60, c.zPlane, 400, 256);
        Scene t = z;
        t.receiver = test::tiltedReceiver({0, 0, c.zPlane}, 40, 2000, 256);
        for (SplatKind splat : {SplatKind::Nearest, SplatKind::Bilinear}) {
            z.render.splat = t.render.splat = splat;
            const Surface s = makeInitialSurface(z.surface);
            const double onZ = sum(renderOf(z, s)) * z.receiver.pixelAreaMm2();
            const double onTilted = sum(renderOf(t, s)) * t.receiver.pixelAreaMm2();
            const double expected =
                flatApertureFluxW(z, 0.0) *
                (c.material == MaterialType::Reflective ? z.material.reflectance : 1.0);
            EXPECT_NEAR(onTilted / expected, 1.0, 1e-3) << int(splat);
            EXPECT_NEAR(onTilted / onZ, 1.0, 1e-9) << int(splat);
        }
    }
}

TEST(Receiver, TiltedIrradianceIsTheMirrorImageSourcesCosineLaw) {
    // A flat mirror z = 0 under a point light at height h sends the light of its mirror image,
    // intensity R I at (0, 0, -h), onto a plane tilted by 40 degrees: at a point X of the plane,
    // with d = X - S', E = R I |n . d| / |d|^3, for every pixel whose ray from S' meets the
    // mirror (with a margin). A renderer that ignored the tilt (or the cosine) would be off by
    // 10% or more over most of the plane.
    const double h = 60, a = 40;
    Scene scene = test::flatScene(MaterialType::Reflective, LightType::Point, a, 12, h, 150, 1, 1);
    scene.receiver = test::tiltedReceiver({0, 0, 150}, 40, 60, 48);
    scene.render.samplesPerPatch = 65536;
    scene.render.splat = SplatKind::Bilinear;
    const Surface s = makeInitialSurface(scene.surface);
    const std::vector<double> img = renderOf(scene, s);
    const Receiver& rc = scene.receiver;
    const ReceiverAxes ax = rc.axes();
    const Vec3d source{0, 0, -h};
    const double ri = scene.material.reflectance * scene.light.intensityWPerSr;
    double sumRel = 0, sumRel2 = 0, maxRel = 0, minCos = 1;
    int n = 0;
    for (int row = 0; row < rc.height; ++row)
        for (int col = 0; col < rc.width; ++col) {
            const double u = rc.x0Mm + (col + 0.5) * rc.pixelWidthMm();
            const double v = rc.y1Mm - (row + 0.5) * rc.pixelHeightMm();
            const Vec3d x = rc.pointMm(u, v);
            const Vec3d d = x - source;
            // Where the ray from S' crosses the mirror, 3 mm inside its edge.
            const double t = h / d.z;
            if (std::fabs(t * d.x) > a - 3 || std::fabs(t * d.y) > a - 3) continue;
            const double r = length(d);
            const double cosTheta = std::fabs(dot(ax.normal, d)) / r;
            const double expected = ri * cosTheta / (r * r);
            const double rel = img[std::size_t(row) * rc.width + col] / expected - 1;
            sumRel += rel;
            sumRel2 += rel * rel;
            maxRel = std::max(maxRel, std::fabs(rel));
            minCos = std::min(minCos, cosTheta);
            ++n;
        }
    ASSERT_GT(n, rc.width * rc.height / 2);
    EXPECT_LT(minCos, 0.85);  // the cosine matters somewhere on the plane
    const double meanRel = sumRel / n, rmsRel = std::sqrt(sumRel2 / n);
    RecordProperty("rms_relative_error", std::to_string(rmsRel));
    std::printf("pixels %d: mean %.2e rms %.2e max %.2e relative error\n", n, meanRel, rmsRel,
                maxRel);
    // Measured: mean -4e-7, RMS 4e-5, max 3e-4 (65,536 Hammersley samples per patch).
    EXPECT_LT(std::fabs(meanRel), 1e-4);
    EXPECT_LT(rmsRel, 5e-4);
    EXPECT_LT(maxRel, 3e-3);
}

}  // namespace
}  // namespace caustic
