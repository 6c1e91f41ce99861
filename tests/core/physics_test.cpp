// Optional physics (physics.h): Fresnel, absorption, dispersion, an extended source. Each
// against a closed form that the paper's model would miss; off, the paper's model exactly.
#include "caustic/scene/physics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "caustic/base/error.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/flux.h"
#include "caustic/scene/scene_io.h"
#include "test_scenes.h"

namespace caustic {
namespace {

using test::renderFlux;
using test::total;
using test::wavy;

// A directional light at `thetaDeg` from the normal onto a flat 20 mm refractor; the receiver
// `depthMm` below is wide enough for the whole refracted beam.
Scene obliqueBeam(double thetaDeg, double depthMm) {
    Scene s = test::flatScene(MaterialType::Refractive, LightType::Directional, 10, 8, 0, -depthMm,
                              10 + 2 * depthMm, 64);
    const double t = thetaDeg * kPi / 180;
    s.light.direction = {std::sin(t), 0, -std::cos(t)};
    return s;
}

TEST(Physics, FresnelReflectanceMatchesTheAngleForms) {
    // Rs = sin^2(ti - tt) / sin^2(ti + tt), Rp = tan^2(ti - tt) / tan^2(ti + tt): independent of
    // the cosine form in physics.h.
    for (double n2 : {1.33, 1.5, 2.4}) {
        EXPECT_NEAR(fresnelReflectance(1.0, 1.0 / n2), std::pow((1 - n2) / (1 + n2), 2), 1e-15);
        for (double deg : {10.0, 45.0, 70.0, 89.0}) {
            const double ti = deg * kPi / 180, tt = std::asin(std::sin(ti) / n2);
            const double rs = std::pow(std::sin(ti - tt) / std::sin(ti + tt), 2);
            const double rp = std::pow(std::tan(ti - tt) / std::tan(ti + tt), 2);
            EXPECT_NEAR(fresnelReflectance(std::cos(ti), 1.0 / n2), 0.5 * (rs + rp), 1e-12);
        }
    }
    EXPECT_EQ(fresnelReflectance(std::cos(50 * kPi / 180), 1.5), 1.0);  // beyond 41.8 degrees
}

TEST(Physics, NeutralPhysicsReproducesThePapersModel) {
    // Fresnel at an interface of equal indices reflects nothing: the physics path must then give
    // the paper's image (up to float rounding), on a surface that scatters the light.
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 200, -100, 75, 64);
    scene.material.ior = scene.material.iorOutside;
    const Surface s = wavy(scene, 0.5, 3);
    const std::vector<double> paper = renderFlux(scene, s);
    scene.material.fresnel = true;
    ASSERT_TRUE(makePhysicsParams(scene, s.grid()).any());
    EXPECT_LT(test::relativeL2(renderFlux(scene, s), paper), 1e-6);
}

TEST(Physics, FresnelAtNormalIncidenceTransmitsTheClosedForm) {
    // A refractor transmits 1 - ((n1 - n2) / (n1 + n2))^2, a bare dielectric reflects the rest.
    Scene scene = obliqueBeam(0, 20);
    scene.material.fresnel = true;
    const Surface s = makeInitialSurface(scene.surface);
    const double r0 = std::pow((1.0 - 1.5) / (1.0 + 1.5), 2);
    const double through = flatApertureFluxW(scene, 0.0);
    EXPECT_NEAR(total(renderFlux(scene, s)) / through, 1 - r0, 1e-5);

    Scene mirror = scene;
    mirror.material.type = MaterialType::Reflective;
    mirror.receiver.zMm = 20;
    EXPECT_NEAR(total(renderFlux(mirror, s)) / through, r0, 1e-5);
}

TEST(Physics, FresnelAtSixtyDegreesTransmitsTheClosedForm) {
    Scene scene = obliqueBeam(60, 20);
    scene.material.fresnel = true;
    const Surface s = makeInitialSurface(scene.surface);
    const double ti = 60 * kPi / 180, tt = std::asin(std::sin(ti) / 1.5);
    const double rs = std::pow(std::sin(ti - tt) / std::sin(ti + tt), 2);
    const double rp = std::pow(std::tan(ti - tt) / std::tan(ti + tt), 2);
    const double t = 1 - 0.5 * (rs + rp);  // 0.911
    EXPECT_NEAR(total(renderFlux(scene, s)) / flatApertureFluxW(scene, 0.0), t, 1e-5);
}

TEST(Physics, AbsorptionFollowsBeerLambertOverThePath) {
    // At 40 degrees the refracted path to a receiver 100 mm deep is 100 / cos(theta_t) mm.
    const double alpha = 0.004, depth = 100;
    Scene scene = obliqueBeam(40, depth);
    scene.material.absorptionPerMm = alpha;
    const Surface s = makeInitialSurface(scene.surface);
    const double tt = std::asin(std::sin(40 * kPi / 180) / 1.5);
    const double expected = std::exp(-alpha * depth / std::cos(tt));  // 0.63
    EXPECT_NEAR(total(renderFlux(scene, s)) / flatApertureFluxW(scene, 0.0), expected, 1e-5);
}

TEST(Physics, OneWavelengthIsTheCauchyIndex) {
    // Dispersion with a single wavelength renders as the scene with n(lambda) as its index.
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 200, -100, 75, 64);
    const Surface s = wavy(scene, 0.5, 5);
    Scene blue = scene;
    blue.material.cauchyBUm2 = 0.0042;
    blue.material.wavelengthsNm = {450};
    Scene mono = scene;
    const double l = 0.45, ld = kCauchyReferenceNm * 1e-3;
    mono.material.ior = 1.5 + 0.0042 * (1 / (l * l) - 1 / (ld * ld));  // 1.5083
    const std::vector<double> a = renderFlux(blue, s), b = renderFlux(mono, s);
    EXPECT_LT(test::relativeL2(a, b), 1e-5);
    // ... and differs from the reference index (the test can tell them apart).
    EXPECT_GT(test::relativeL2(renderFlux(scene, s), b), 3e-3);
}

TEST(Physics, WavelengthsShareTheFluxEqually) {
    // Two wavelengths: the image is the mean of the two monochrome images, up to the binomial
    // noise of which samples get which wavelength (~1000 samples per pixel here).
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 8, 200, -100, 75, 32);
    scene.material.cauchyBUm2 = 0.1;  // strong, so that the two images differ clearly
    const Surface s = wavy(scene, 3.0, 7);
    std::vector<std::vector<double>> mono;
    for (double nm : {450.0, 650.0}) {
        Scene m = scene;
        m.material.wavelengthsNm = {nm};
        mono.push_back(renderFlux(m, s, 16384));
    }
    scene.material.wavelengthsNm = {450, 650};
    const std::vector<double> both = renderFlux(scene, s, 16384);
    std::vector<double> mean(both.size());
    for (std::size_t i = 0; i < mean.size(); ++i) mean[i] = 0.5 * (mono[0][i] + mono[1][i]);
    ASSERT_GT(test::relativeL2(mono[0], mono[1]), 0.1);
    EXPECT_LT(test::relativeL2(both, mean), 1.5e-2);
    EXPECT_NEAR(total(both) / total(mean), 1.0, 2e-3);
}

TEST(Physics, VectorisedAndScalarPhysicsLoopsGiveTheSameImage) {
    // Fresnel, three wavelengths and absorption trace in the renderer's vectorised physics loop
    // (the absorption's exp in a pass of its own); a vanishing source radius (1e-30 mm, nothing
    // in float next to the light's 200 mm) sends the same samples through the scalar loop. The
    // two images are the same numbers, for a refractor and a mirror, with and without
    // absorption.
    for (const MaterialType m : {MaterialType::Refractive, MaterialType::Reflective})
        for (const double absorptionPerMm : {0.0, 0.004}) {
            Scene scene = test::flatScene(m, LightType::Point, 50, 12, 200,
                                          m == MaterialType::Refractive ? -100 : 300, 150, 64);
            scene.material.fresnel = true;
            scene.material.absorptionPerMm = absorptionPerMm;
            if (m == MaterialType::Refractive) {
                scene.material.cauchyBUm2 = 0.0042;
                scene.material.wavelengthsNm = {450, 550, 650};
            }
            const Surface s = wavy(scene, 0.5, 5);
            Scene scalar = scene;
            scalar.light.radiusMm = 1e-30;
            const std::vector<double> a = renderFlux(scene, s), b = renderFlux(scalar, s);
            ASSERT_GT(total(a), 0.0);
            EXPECT_EQ(a, b);
            // ... and Fresnel (and the absorption) are on in both: less light than without.
            Scene plain = scene;
            plain.material.fresnel = false;
            plain.material.absorptionPerMm = 0;
            EXPECT_LT(total(b), 0.999 * total(renderFlux(plain, s)));
        }
}

TEST(Physics, ExtendedSourceKeepsTheFluxAndBlursTheShadow) {
    // A ball of radius 15 mm, 25 mm above a 100 mm window (equal indices: straight rays) and a
    // receiver 20 mm below it. The solid angle of the aperture is a harmonic function of the
    // light's position, so its ball average is its value at the centre: the flux through the
    // aperture does not change. The point light's shadow of the aperture is the square
    // [-90, 90]^2 (scaled by 45 / 25); the ball's has a penumbra reaching beyond it.
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 25, -20, 300, 120);
    scene.material.ior = scene.material.iorOutside;
    const Surface s = makeInitialSurface(scene.surface);
    auto outside = [&](const std::vector<double>& f) {  // flux beyond [-90, 90]^2 (pixel edges)
        double o = 0;
        for (int y = 0; y < 120; ++y)
            for (int x = 0; x < 120; ++x)
                if (x < 42 || x >= 78 || y < 42 || y >= 78) o += f[y * 120 + x];
        return o;
    };
    const std::vector<double> point = renderFlux(scene, s, 4096, SplatKind::Nearest);
    scene.light.radiusMm = 15;
    const std::vector<double> ball = renderFlux(scene, s, 4096, SplatKind::Nearest);
    const double through = flatApertureFluxW(scene, 0.0);
    EXPECT_NEAR(total(point) / through, 1.0, 1e-4);
    EXPECT_NEAR(total(ball) / through, 1.0, 2e-3);
    EXPECT_LT(outside(point), 1e-4 * through);  // samples on the very edge round outside
    EXPECT_GT(outside(ball), 0.02 * through);   // 3.3%
}

TEST(Physics, SceneKeysAreReadAndChecked) {
    nlohmann::json j = {
        {"version", 1},
        {"light", {{"type", "point"}, {"position", {0, 0, 200}}, {"intensity", 1}, {"radius", 2}}},
        {"surface",
         {{"type", "bspline"},
          {"aperture", {{"x", {-50, 50}}, {"y", {-50, 50}}}},
          {"control_points", {8, 8}}}},
        {"material",
         {{"type", "refractive"},
          {"ior", 1.5},
          {"fresnel", true},
          {"absorption", 0.01},
          {"dispersion", {{"cauchy_b", 0.0042}, {"wavelengths", {450, 550, 650}}}}}},
        {"receiver", {{"z", -100}, {"x", {-75, 75}}, {"y", {-75, 75}}, {"resolution", {16, 16}}}}};
    const Scene s = parseScene(j, "scene.json").scene;
    EXPECT_TRUE(s.material.fresnel);
    EXPECT_DOUBLE_EQ(s.material.absorptionPerMm, 0.01);
    EXPECT_EQ(s.material.wavelengthsNm.size(), 3u);
    EXPECT_DOUBLE_EQ(s.light.radiusMm, 2);
    EXPECT_EQ(optionalPhysics(s).size(), 4u);
    // Absent keys: the paper's model.
    nlohmann::json plain = j;
    plain["material"] = {{"type", "refractive"}, {"ior", 1.5}};
    plain["light"].erase("radius");
    EXPECT_TRUE(optionalPhysics(parseScene(plain, "scene.json").scene).empty());
    const Scene plainScene = parseScene(plain, "scene.json").scene;
    EXPECT_FALSE(
        makePhysicsParams(plainScene, makeInitialSurface(plainScene.surface).grid()).any());
    // Absorption needs a refractor; a Fresnel reflector needs its dielectric's index.
    nlohmann::json bad = j;
    bad["material"] = {{"type", "reflective"}, {"absorption", 0.01}};
    EXPECT_THROW(parseScene(bad, "scene.json"), InputError);
    bad["material"] = {{"type", "reflective"}, {"fresnel", true}};
    EXPECT_THROW(parseScene(bad, "scene.json"), InputError);
    bad["material"] = {{"type", "refractive"}, {"ior", 1.5}, {"absorption", -1}};
    EXPECT_THROW(parseScene(bad, "scene.json"), InputError);
}

}  // namespace
}  // namespace caustic
