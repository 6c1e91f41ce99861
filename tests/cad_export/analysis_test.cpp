// The manufacturability math without any CAD library: curvature, the tessellation bound,
// exact integrals, which side the material lies on, and the thickness checks.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cad_fixtures.h"
#include "caustic/base/error.h"
#include "caustic/manufacturability.h"
#include "caustic/part.h"
#include "caustic/surface_analysis.h"
#include "caustic/tessellation.h"

namespace caustic {
namespace {

TEST(CadAnalysis, CurvaturesOfAParaboloidMatchItsClosedForm) {
    // z = r^2 / (4f), a surface of revolution: meridian curvature z'' / (1 + z'^2)^(3/2),
    // parallel curvature z' / (r (1 + z'^2)^(1/2)), with z' = r / (2f), z'' = 1 / (2f).
    const double f = 30;
    const Surface s = test::paraboloid(40, 12, f, 0);
    for (const auto& [x, y] : {std::pair{0.0, 0.0}, {10.0, 0.0}, {-7.0, 21.0}, {33.0, -35.0}}) {
        const double r = std::hypot(x, y), zr = r / (2 * f), w2 = 1 + zr * zr;
        const double meridian = 1 / (2 * f) / std::pow(w2, 1.5);
        const double parallel = 1 / (2 * f) / std::sqrt(w2);
        const PrincipalCurvatures k = principalCurvatures(s.evaluate(x, y));
        EXPECT_NEAR(k.kMin, std::min(meridian, parallel), 1e-12) << x << ", " << y;
        EXPECT_NEAR(k.kMax, std::max(meridian, parallel), 1e-12) << x << ", " << y;
        EXPECT_NEAR(slopeDeg(s.evaluate(x, y)), std::atan(zr) * 180 / kPi, 1e-9);
    }
}

TEST(CadAnalysis, TessellationBoundHoldsAndIsNotVacuous) {
    // Dense random samples in every triangle of the grid: |z - L| stays within the proven
    // bound, the bound within the tolerance, and the bound is no more than 4x the worst
    // sample (so the grid is not needlessly fine).
    for (const double tol : {1e-3, 1e-2}) {
        const Surface s = test::waterSurface();
        const TessellationGrid g = chooseTessellation(s, tol);
        ASSERT_LE(g.boundMm, tol);
        std::mt19937 rng(7);
        std::uniform_real_distribution<double> u(0, 1);
        double worst = 0;
        for (std::size_t j = 0; j + 1 < g.ysMm.size(); ++j)
            for (std::size_t i = 0; i + 1 < g.xsMm.size(); ++i) {
                const double x0 = g.xsMm[i], x1 = g.xsMm[i + 1], y0 = g.ysMm[j], y1 = g.ysMm[j + 1];
                const double z00 = s.heightAt(x0, y0), z10 = s.heightAt(x1, y0),
                             z11 = s.heightAt(x1, y1), z01 = s.heightAt(x0, y1);
                for (int k = 0; k < 8; ++k) {
                    double a = u(rng), b = u(rng);
                    // The cell's two triangles, split along (x0,y0)-(x1,y1).
                    const double lin = a >= b ? z00 + a * (z10 - z00) + b * (z11 - z10)
                                              : z00 + b * (z01 - z00) + a * (z11 - z01);
                    const double z = s.heightAt(x0 + a * (x1 - x0), y0 + b * (y1 - y0));
                    worst = std::max(worst, std::fabs(z - lin));
                }
            }
        EXPECT_LE(worst, g.boundMm) << tol;
        EXPECT_GE(4 * worst, g.boundMm) << tol;
    }
}

TEST(CadAnalysis, HeightIntegralIsExactForBicubicPolynomials) {
    // The quasi-interpolant reproduces polynomials of degree <= 3 per axis exactly, and two
    // Gauss points per span and axis integrate them exactly.
    Surface s({-3, 5, -2, 4}, 9, 7, {});
    auto f = [](double x, double y) {
        return 1 + 0.1 * x - 0.2 * y + 0.01 * x * y + 0.003 * x * x - 0.002 * y * y * y +
               0.0004 * x * x * x * y * y;
    };
    s.fitFunction(f);
    // Integral of x^p y^q over [a,b] x [c,d].
    auto mono = [](int p, int q) {
        auto one = [](int k, double lo, double hi) {
            return (std::pow(hi, k + 1) - std::pow(lo, k + 1)) / (k + 1);
        };
        return one(p, -3, 5) * one(q, -2, 4);
    };
    const double exact = mono(0, 0) + 0.1 * mono(1, 0) - 0.2 * mono(0, 1) + 0.01 * mono(1, 1) +
                         0.003 * mono(2, 0) - 0.002 * mono(0, 3) + 0.0004 * mono(3, 2);
    EXPECT_NEAR(heightIntegralMm3(s), exact, 1e-12 * std::fabs(exact));
}

TEST(CadAnalysis, ShellVolumeOfATiltedPlaneIsThicknessTimesItsArea) {
    Surface s({-10, 30, 0, 20}, 8, 6, {});
    s.fitFunction([](double x, double y) { return 0.1 * x + 0.05 * y; });
    const double area = 40 * 20 * std::sqrt(1 + 0.01 + 0.0025);
    for (const int side : {-1, 1})
        EXPECT_NEAR(shellVolumeMm3(s, 3, side), 3 * area, 1e-9 * area) << side;
}

TEST(CadAnalysis, ShellVolumeFollowsSteinersFormulaForAParaboloid) {
    // Offsetting a bowl downwards (the material below) swells it, upwards shrinks it: the
    // t^2 term is +-t^2 * integral of H dA. The two sides differ by exactly twice that.
    const Surface s = test::paraboloid(20, 12, 25, 0);
    const double t = 2;
    const double below = shellVolumeMm3(s, t, -1), above = shellVolumeMm3(s, t, 1);
    EXPECT_GT(below, above);
    // Mean-curvature integral by a crude, independent midpoint rule.
    double h = 0;
    const int n = 1000;
    const double d = 40.0 / n;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const HeightDerivatives e = s.evaluate(-20 + (i + 0.5) * d, -20 + (j + 0.5) * d);
            const PrincipalCurvatures k = principalCurvatures(e);
            h += 0.5 * (k.kMin + k.kMax) * std::sqrt(1 + e.zx * e.zx + e.zy * e.zy) * d * d;
        }
    EXPECT_NEAR(below - above, 2 * t * t * h, 1e-6 * (below - above));
}

Scene sceneWith(MaterialType m, double ior, double iorOutside, double lightZ, double receiverZ) {
    Scene sc = test::waterScene().scene;
    sc.material.type = m;
    sc.material.ior = ior;
    sc.material.iorOutside = iorOutside;
    sc.light.positionMm = {0, 0, lightZ};
    sc.receiver.zMm = receiverZ;
    return sc;
}

TEST(CadPart, MaterialLiesInTheDenserMediumOrBehindTheMirror) {
    const Surface s = test::waterSurface();
    const SurfaceAnalysis a = analyseSurface(s, 1e-2);
    using MT = MaterialType;
    // Water below the surface, light above: the blank is the water.
    EXPECT_EQ(materialSide(sceneWith(MT::Refractive, 1.33, 1.0, 200, -100), a), -1);
    // Light inside glass leaving into air: the glass is on the light's side.
    EXPECT_EQ(materialSide(sceneWith(MT::Refractive, 1.0, 1.5, 200, -100), a), 1);
    EXPECT_EQ(materialSide(sceneWith(MT::Refractive, 1.5, 1.0, -200, 100), a), 1);
    // A mirror lit from above has its material below, and the reverse.
    EXPECT_EQ(materialSide(sceneWith(MT::Reflective, 1, 1, 200, 300), a), -1);
    EXPECT_EQ(materialSide(sceneWith(MT::Reflective, 1, 1, -200, -300), a), 1);
    Scene up = sceneWith(MT::Reflective, 1, 1, 0, -300);
    up.light.type = LightType::Directional;
    up.light.direction = {0, 0, 1};  // travelling up: it comes from below
    EXPECT_EQ(materialSide(up, a), 1);
}

TEST(CadPart, FlatBackInsideTheHeightRangeIsRefused) {
    const Surface s = test::waterSurface();
    const SurfaceAnalysis a = analyseSurface(s, 1e-3);
    const Scene sc = test::waterScene().scene;
    const double range = a.zMax.value - a.zMin.value;
    ExportOptions o;
    o.thicknessMm = range - 0.01;
    o.thicknessKey = "--thickness";
    try {
        resolvePart(sc, a, o);
        FAIL() << "a back inside the surface was accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.pointer(), "--thickness");
        EXPECT_NE(std::string(e.what()).find("cuts through"), std::string::npos) << e.what();
    }
    o.thicknessMm = range + 0.01;
    const PartSpec p = resolvePart(sc, a, o);
    EXPECT_NEAR(p.minThicknessMm, 0.01, 1e-12);
    EXPECT_NEAR(p.backZMm, a.zMax.value - range - 0.01, 1e-12);
    // Default: the minimum thickness beyond the range.
    o.thicknessMm.reset();
    o.minThicknessMm = 1.5;
    EXPECT_NEAR(resolvePart(sc, a, o).minThicknessMm, 1.5, 1e-12);
}

TEST(CadPart, ShellThickerThanTheRadiusOnTheMaterialSideIsRefused) {
    // A dome z = -r^2 / (4f) lit from above: a mirror whose material lies below, where the
    // dome's centre of curvature is; the radius there is smallest at the apex, 2f.
    const double f = 10;
    const Surface s = test::paraboloid(10, 11, -f, 0);
    const SurfaceAnalysis a = analyseSurface(s, 1e-4);
    EXPECT_NEAR(1 / a.maxCurvatureDown.value, 2 * f, 1e-9);
    Scene sc = sceneWith(MaterialType::Reflective, 1, 1, 200, 300);
    ExportOptions o;
    o.back = BackKind::Shell;
    o.thicknessMm = 2 * f * 0.99;
    EXPECT_NO_THROW(resolvePart(sc, a, o));
    o.thicknessMm = 2 * f * 1.01;
    EXPECT_THROW(resolvePart(sc, a, o), InputError);
    // The same dome lit from below has its material above, on the convex side: any shell.
    sc.light.positionMm.z = -200;
    o.thicknessMm = 100;
    EXPECT_NO_THROW(resolvePart(sc, a, o));
}

TEST(CadManufacturability, ConcaveRadiusSlopeAndToolWarnings) {
    // A bowl milled from above: its smallest concave radius is the apex's 2f; its steepest
    // slope is at the corners, atan(a sqrt(2) / (2f)).
    const double f = 25, half = 20;
    const Surface s = test::paraboloid(half, 11, f, 0);  // 8 spans: x = 0 is a border
    const SurfaceAnalysis a = analyseSurface(s, 1e-3);
    const Scene sc = sceneWith(MaterialType::Refractive, 1.5, 1.0, 200, -100);
    ExportOptions o;
    o.toolRadiusMm = 2 * f * 0.99;
    o.maxSlopeDeg = 40;
    ManufacturabilityReport r = assessPart(s, a, resolvePart(sc, a, o), o);
    EXPECT_NEAR(r.minConcaveRadiusMm, 2 * f, 1e-9);
    EXPECT_NEAR(r.minConcaveXMm, 0, 1e-12);
    EXPECT_NEAR(a.maxSlopeDeg.value, std::atan(half * std::sqrt(2) / (2 * f)) * 180 / kPi, 1e-9);
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
    o.toolRadiusMm = 2 * f * 1.01;
    o.maxSlopeDeg = 25;
    r = assessPart(s, a, resolvePart(sc, a, o), o);
    ASSERT_EQ(r.warnings.size(), 2u);
    EXPECT_NE(r.warnings[0].find("slopes"), std::string::npos) << r.warnings[0];
    EXPECT_NE(r.warnings[1].find("gouges"), std::string::npos) << r.warnings[1];
    const nlohmann::json j = toJson(r);
    EXPECT_FALSE(j["min_concave_radius_mm"]["ok"].get<bool>());
    EXPECT_FALSE(j["max_slope_deg"]["ok"].get<bool>());
    // Turned over (milled from below, material above), the bowl is nowhere concave.
    const Scene flipped = sceneWith(MaterialType::Refractive, 1.0, 1.5, 200, -100);
    r = assessPart(s, a, resolvePart(flipped, a, o), o);
    EXPECT_TRUE(std::isinf(r.minConcaveRadiusMm));
    EXPECT_TRUE(toJson(r)["min_concave_radius_mm"]["value"].is_null());
}

// A mesh of 5 x 3 vertices over [-2, 2] x [0, 2] folded along x = 0: z = a |x|. Within each
// quad both triangles lie in one plane, so the only creases are the two edges on x = 0, each
// turning the normal by 2 atan(a): a valley seen from above.
Surface foldedSheet(double a) {
    Surface s(SurfaceKind::Mesh, Shading::Flat, {-2, 2, 0, 2}, 5, 3, {});
    s.fitFunction([a](double x, double) { return a * std::fabs(x); });
    return s;
}

TEST(CadAnalysis, MeshCreasesOfAFoldedSheet) {
    const double a = 0.3;
    const SurfaceAnalysis an = analyseSurface(foldedSheet(a), 1e-3);
    EXPECT_EQ(an.kind, SurfaceKind::Mesh);
    ASSERT_TRUE(an.creases.has_value());
    const CreaseAnalysis& c = *an.creases;
    EXPECT_EQ(c.edges, 4 * 2 * 3 - 4 - 2);  // three per quad, less those on the border
    const double fold = 2 * std::atan(a) * 180 / kPi;
    EXPECT_NEAR(c.maxDeg.value, fold, 1e-12);
    EXPECT_NEAR(c.maxDeg.xMm, 0, 1e-12);
    EXPECT_NEAR(c.maxValleyUpDeg.value, fold, 1e-12);
    EXPECT_EQ(c.valleysUp, 2);
    EXPECT_EQ(c.valleysDown, 0);
    EXPECT_EQ(c.maxValleyDownDeg.value, 0);
    // Planar pieces: exact height range, slope, integral and area; no curvature.
    EXPECT_NEAR(an.zMin.value, 0, 1e-15);
    EXPECT_NEAR(an.zMax.value, 2 * a, 1e-15);
    EXPECT_NEAR(an.maxSlopeDeg.value, std::atan(a) * 180 / kPi, 1e-12);
    EXPECT_NEAR(an.heightIntegralMm3, 2 * (2 * (a * 2 * 2 / 2)), 1e-12);  // 2 mm of two wedges
    EXPECT_NEAR(an.areaMm2, 8 * std::sqrt(1 + a * a), 1e-12);
    EXPECT_EQ(an.maxCurvatureUp.value, 0);
    EXPECT_EQ(an.sampleBoundMm, 0);
}

TEST(CadManufacturability, BallEndMillLeavesMaterialInAMeshsConcaveCreases) {
    // Milled from above (material below), the fold is a concave crease: a ball of radius r
    // touching both planes stands r (1 / cos(theta / 2) - 1) above its bottom. From below
    // (material above) it is convex: nothing is left.
    const double a = 0.3, r = 2;
    const Surface s = foldedSheet(a);
    const SurfaceAnalysis an = analyseSurface(s, 1e-3);
    ExportOptions o;
    o.toolRadiusMm = r;
    o.chordToleranceMm = 1e-3;
    const Scene below = test::sceneFor(s, sceneWith(MaterialType::Refractive, 1.5, 1.0, 200, -100));
    ManufacturabilityReport rep = assessPart(s, an, resolvePart(below, an, o), o);
    ASSERT_TRUE(rep.creases && rep.creases->uncutMm);
    const double uncut = r * (std::sqrt(1 + a * a) - 1);  // 1 / cos(atan a) = sqrt(1 + a^2)
    EXPECT_NEAR(*rep.creases->uncutMm, uncut, 1e-12);
    EXPECT_EQ(rep.creases->concaveCreases, 2);
    ASSERT_EQ(rep.warnings.size(), 1u);
    EXPECT_NE(rep.warnings[0].find("concave creases"), std::string::npos) << rep.warnings[0];
    nlohmann::json j = toJson(rep);
    EXPECT_EQ(j["checks"], (nlohmann::json{"thickness_mm", "max_slope_deg", "creases"}));
    EXPECT_FALSE(j["creases"]["ok"].get<bool>());
    EXPECT_TRUE(j["min_concave_radius_mm"].is_null());
    EXPECT_EQ(j["surface"]["kind"], "mesh");
    const Scene above = test::sceneFor(s, sceneWith(MaterialType::Refractive, 1.0, 1.5, 200, -100));
    rep = assessPart(s, an, resolvePart(above, an, o), o);
    EXPECT_EQ(rep.creases->concaveCreases, 0);
    EXPECT_EQ(*rep.creases->uncutMm, 0);
    EXPECT_TRUE(rep.warnings.empty());
    EXPECT_TRUE(toJson(rep)["creases"]["ok"].get<bool>());
}

TEST(CadAnalysis, FacetStepsAreTheLargestDifferenceAtAnEdgesEnd) {
    // Two facets side by side: the left flat at 1, the right rising 0.5 along y through 0:
    // along x = 0 the step is |1 - (-0.25)| = 1.25 at y = 0 and |1 - 0.25| = 0.75 at y = 1.
    const Surface s(SurfaceKind::Facets, Shading::Flat, {-1, 1, 0, 1}, 2, 1, {1, 0, 0, 0, 0, 0.5});
    const SurfaceAnalysis an = analyseSurface(s, 1e-3);
    ASSERT_TRUE(an.steps.has_value());
    EXPECT_EQ(an.steps->sharedEdges, 1);
    EXPECT_NEAR(an.steps->maxStepMm.value, 1.25, 1e-15);
    EXPECT_NEAR(an.steps->maxStepMm.xMm, 0, 1e-15);
    EXPECT_NEAR(an.steps->maxStepMm.yMm, 0, 1e-15);
    EXPECT_NEAR(an.zMin.value, -0.25, 1e-15);
    EXPECT_NEAR(an.zMax.value, 1, 1e-15);
    EXPECT_NEAR(an.heightIntegralMm3, 1 * 1 + 0 * 1, 1e-15);
    EXPECT_NEAR(an.maxSlopeDeg.value, std::atan(0.5) * 180 / kPi, 1e-12);
}

TEST(CadManufacturability, ChecksAreNamedPerKindAndAShellIsRefusedForMeshesAndFacets) {
    const Scene water = test::waterScene().scene;
    ExportOptions o;
    o.toolRadiusMm = 3;  // wider than the 5 mm facets' half
    const Surface spline = test::waterSurface();
    SurfaceAnalysis an = analyseSurface(spline, 1e-3);
    EXPECT_EQ(toJson(assessPart(spline, an, resolvePart(water, an, o), o))["checks"],
              (nlohmann::json{"thickness_mm", "max_slope_deg", "min_concave_radius_mm"}));
    const Surface facets = test::randomFacets();
    an = analyseSurface(facets, 1e-3);
    const Scene scene = test::sceneFor(facets, water);
    const ManufacturabilityReport r = assessPart(facets, an, resolvePart(scene, an, o), o);
    const nlohmann::json j = toJson(r);
    EXPECT_EQ(j["checks"], (nlohmann::json{"thickness_mm", "max_slope_deg", "facet_steps",
                                           "inside_corners", "facet_size_mm"}));
    EXPECT_EQ(j["facet_size_mm"]["narrower_than_tool"], 30);
    EXPECT_FALSE(j["facet_size_mm"]["ok"].get<bool>());
    EXPECT_TRUE(j["facet_steps"].is_null());  // the built part's walls (addFacetedPart) come later
    // A mirror defaults to a flat back for these kinds; a shell is refused, naming the key.
    Scene mirror = test::sceneFor(facets, test::reflectorScene().scene);
    EXPECT_EQ(resolvePart(mirror, an, ExportOptions{}).back, BackKind::Flat);
    o.back = BackKind::Shell;
    o.backKey = "--back";
    try {
        resolvePart(mirror, an, o);
        FAIL() << "a shell of a facet grid was accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.pointer(), "--back");
        EXPECT_NE(std::string(e.what()).find("facets"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace caustic
