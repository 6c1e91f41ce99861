// The surfaces beside the B-spline (surface.h, mesh_patch.h): a triangle mesh over a vertex grid,
// flat and smoothly shaded, and disconnected facets. Their layout, their geometry against closed
// forms, their renders against the B-spline's where the surfaces are equal, flux conservation,
// and their files. The derivatives are in derivative_test.cpp (the mesh and facet cases).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "caustic/base/error.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/scene_io.h"
#include "caustic/scene/surface.h"
#include "test_scenes.h"
#include "test_vectors.h"

namespace caustic {
namespace {

using test::dotProduct;
using test::randomVector;

const Aperture kAperture{-20, 30, -10, 15};

Surface surfaceOf(SurfaceKind kind, Shading shading, int nx, int ny, unsigned seed) {
    Surface s(kind, shading, kAperture, nx, ny, {});
    s.heightsMm() = randomVector(s.controlCount(), seed);
    return s;
}

TEST(SurfaceKinds, LayoutOfEachKind) {
    const Surface b(kAperture, 7, 6, {});
    EXPECT_EQ(b.grid().patchCount(), 4 * 3);
    EXPECT_EQ(b.controlCount(), 42);
    const Surface m(SurfaceKind::Mesh, Shading::Flat, kAperture, 7, 6, {});
    EXPECT_EQ(m.grid().patchCount(), 6 * 5);
    EXPECT_EQ(m.controlCount(), 42);
    EXPECT_EQ(m.grid().windowCount(), 9 * 8);
    EXPECT_DOUBLE_EQ(m.grid().controlXMm(6), 30.0);  // the last vertex on the aperture's edge
    const Surface f(SurfaceKind::Facets, Shading::Flat, kAperture, 7, 6, {});
    EXPECT_EQ(f.grid().patchCount(), 42);
    EXPECT_EQ(f.controlCount(), 3 * 42);
    EXPECT_EQ(f.grid().windowCount(), 16 * 42);
    EXPECT_DOUBLE_EQ(f.grid().controlXMm(0), -20 + 25.0 / 7);  // a facet's centre
    for (const Surface* s : {&b, &m, &f}) {
        EXPECT_DOUBLE_EQ(s->grid().x1Mm(), kAperture.x1Mm);
        EXPECT_DOUBLE_EQ(s->grid().y1Mm(), kAperture.y1Mm);
    }
}

TEST(SurfaceKinds, FoldIsTheTransposeOfExpand) {
    // <E p, w> = <p, E^T w>: the renderers' J^T w over the window grid is J^T w over the
    // parameters.
    for (SurfaceKind kind : {SurfaceKind::BSpline, SurfaceKind::Mesh, SurfaceKind::Facets}) {
        for (int n : {2, 3, 6}) {
            if (n < minimumGridPoints(kind)) continue;
            const Surface s(kind, Shading::Flat, kAperture, n + 1, n, {});
            const SurfaceGrid& g = s.grid();
            const std::vector<double> p = randomVector(g.parameterCount(), 3 + n);
            const std::vector<double> w = randomVector(g.windowCount(), 5 + n);
            std::vector<double> ep(g.windowCount()), etw(g.parameterCount());
            expandWindows(g, p.data(), ep.data());
            foldWindows(g, w.data(), etw.data());
            EXPECT_NEAR(dotProduct(ep, w), dotProduct(p, etw), 1e-12 * g.windowCount())
                << surfaceKindName(kind) << " " << n;
        }
    }
}

TEST(SurfaceKinds, PatchFormsAreTheSurfaceAtEverySample) {
    // The renderers' patch forms (from the window grid) against Surface::evaluate (from the
    // parameters): heights and slopes of the triangles and facets, and the mesh's ghosts giving
    // one-sided vertex slopes at the border.
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> uv(0.0f, 1.0f);
    for (SurfaceKind kind : {SurfaceKind::Mesh, SurfaceKind::Facets}) {
        const Surface s = surfaceOf(kind, Shading::Flat, 5, 4, 9);
        const SurfaceGrid& g = s.grid();
        Scene scene =
            test::flatScene(MaterialType::Reflective, LightType::Directional, 1, 4, 1, 50, 10, 8);
        const TraceParams p = makeTraceParams(scene, g, 16);
        std::vector<double> w(g.windowCount());
        expandWindows(g, s.heightsMm().data(), w.data());
        for (int patch = 0; patch < g.patchCount(); ++patch) {
            const int pi = patch % g.spansX(), pj = patch / g.spansX();
            for (int t = 0; t < 20; ++t) {
                const double u = uv(rng), v = uv(rng);
                const double x = g.x0Mm + (pi + u) * g.hxMm, y = g.y0Mm + (pj + v) * g.hyMm;
                const HeightDerivatives d = s.evaluate(x, y);
                SpanSample<double> e;
                if (kind == SurfaceKind::Mesh) {
                    TrianglePair<double> f;
                    makeMeshPatch(w.data() + g.windowStart(pi, pj), g.windowNx(), 0.0, false, f);
                    e = evalSpanPoly(f, u, v);
                } else {
                    SpanPoly<double> f;
                    makeSpanPoly(w.data() + g.windowStart(pi, pj), g.windowNx(), 0.0, f);
                    e = evalSpanPoly(f, u, v);
                }
                EXPECT_NEAR(e.z, d.z, 1e-12);
                EXPECT_NEAR(e.zu, d.zx * g.hxMm, 1e-12);
                EXPECT_NEAR(e.zv, d.zy * g.hyMm, 1e-12);
            }
        }
        (void)p;
    }
    // Smooth shading at the border vertex (0, 0) of the lower triangle: the slopes there are
    // one-sided differences, h(1, 0) - h(0, 0) and h(0, 1) - h(0, 0).
    const Surface s = surfaceOf(SurfaceKind::Mesh, Shading::Smooth, 4, 4, 2);
    const SurfaceGrid& g = s.grid();
    std::vector<double> w(g.windowCount());
    expandWindows(g, s.heightsMm().data(), w.data());
    TrianglePair<double> f;
    makeMeshPatch(w.data() + g.windowStart(0, 0), g.windowNx(), 0.0, true, f);
    const SpanSample<double> e = evalSpanPoly(f, 0.0, 0.0);
    EXPECT_NEAR(e.zu, s.heightMm(1, 0) - s.heightMm(0, 0), 1e-12);
    EXPECT_NEAR(e.zv, s.heightMm(0, 1) - s.heightMm(0, 0), 1e-12);
    // ... and at the interior vertex (1, 1), central differences.
    makeMeshPatch(w.data() + g.windowStart(1, 1), g.windowNx(), 0.0, true, f);
    const SpanSample<double> c = evalSpanPoly(f, 0.0, 0.0);
    EXPECT_NEAR(c.zu, 0.5 * (s.heightMm(2, 1) - s.heightMm(0, 1)), 1e-12);
    EXPECT_NEAR(c.zv, 0.5 * (s.heightMm(1, 2) - s.heightMm(1, 0)), 1e-12);
}

// A scene whose surface is the plane z = 0.3 x - 0.2 y + 1 as the given kind, with n patches per
// axis: every kind then has the same patches, the same sample points and the same geometry.
Scene planeScene(SurfaceKind kind, Shading shading, int n) {
    Scene scene =
        test::flatScene(MaterialType::Reflective, LightType::Point, 20, 4, 150, 90, 90, 48);
    scene.render.samplesPerPatch = 256;
    scene.render.splat = SplatKind::Bilinear;
    scene.surface.kind = kind;
    scene.surface.shading = shading;
    scene.surface.nx = scene.surface.ny = kind == SurfaceKind::BSpline ? n + 3
                                          : kind == SurfaceKind::Mesh  ? n + 1
                                                                       : n;
    return scene;
}

Image renderPlane(const Scene& scene) {
    Surface s = makeInitialSurface(scene.surface);
    s.fitFunction([](double x, double y) { return 0.3 * x - 0.2 * y + 1; });
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    return r.render(s);
}

TEST(SurfaceKinds, PlanarMeshAndFacetsCastTheBSplinePlanesCaustic) {
    const Image reference = renderPlane(planeScene(SurfaceKind::BSpline, Shading::Flat, 6));
    ASSERT_GT(reference.sum(), 0);
    for (auto [kind, shading] : {std::pair{SurfaceKind::Mesh, Shading::Flat},
                                 std::pair{SurfaceKind::Mesh, Shading::Smooth},
                                 std::pair{SurfaceKind::Facets, Shading::Flat}}) {
        const Image img = renderPlane(planeScene(kind, shading, 6));
        EXPECT_LT(test::relativeL2(img.pixels, reference.pixels), 1e-5)
            << surfaceKindName(kind) << " " << shadingName(shading);
    }
}

TEST(SurfaceKinds, TiltedFacetsReflectWhereTheMirrorLawSays) {
    // Two facets under light straight down, tilted by +-a about y: each sends its light along
    // r = d - 2 (d.n) n; the centroid of its spot on z = H is its centre plus (H - z_c) r / r.z
    // (the facet is planar, so the hits' mean is the centre's hit).
    Scene scene =
        test::flatScene(MaterialType::Reflective, LightType::Directional, 10, 2, 0, 100, 80, 160);
    scene.surface.kind = SurfaceKind::Facets;
    scene.surface.nx = 2;
    scene.surface.ny = 1;
    scene.material.reflectance = 1.0;
    scene.render.samplesPerPatch = 4096;
    scene.render.splat = SplatKind::Bilinear;
    Surface s = makeInitialSurface(scene.surface);
    const double slope = 0.1, hx = s.grid().hxMm;  // dz/dx of the facets: +0.1 and -0.1
    s.heightsMm() = {2.0, 2.0, slope * hx, -slope * hx, 0.0, 0.0};
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    const Image img = r.render(s);
    const Receiver& rc = scene.receiver;
    for (int f = 0; f < 2; ++f) {
        const double sx = f == 0 ? slope : -slope;  // facet 0 sends its light to -x
        const Vec3d n = normalize(Vec3d{-sx, 0, 1});
        const Vec3d d{0, 0, -1};
        const Vec3d out = d - 2 * dot(d, n) * n;
        const double xc = s.grid().controlXMm(f);
        const double expected = xc + (rc.zMm - 2.0) * out.x / out.z;
        // The centroid of the image's half on the facet's side (the spots do not overlap).
        double sum = 0, sumX = 0;
        for (int row = 0; row < rc.height; ++row)
            for (int col = f == 0 ? 0 : rc.width / 2; col < (f == 0 ? rc.width / 2 : rc.width);
                 ++col) {
                const double e = img.at(col, row);
                sum += e;
                sumX += e * (rc.x0Mm + (col + 0.5) * rc.pixelWidthMm());
            }
        ASSERT_GT(sum, 0);
        EXPECT_NEAR(sumX / sum, expected, 0.02) << "facet " << f;
    }
}

TEST(SurfaceKinds, FluxIsConservedWhateverTheFacetsAndTriangles) {
    // Light straight down carries E |n . D| = E hx hy per unit patch area whatever the tilt: a
    // mirror of reflectance R sends R E A onto a receiver that catches every ray.
    for (auto [kind, shading] : {std::pair{SurfaceKind::Mesh, Shading::Flat},
                                 std::pair{SurfaceKind::Mesh, Shading::Smooth},
                                 std::pair{SurfaceKind::Facets, Shading::Flat}}) {
        Scene scene = test::flatScene(MaterialType::Reflective, LightType::Directional, 10, 5, 0,
                                      40, 200, 64);
        scene.surface.kind = kind;
        scene.surface.shading = shading;
        scene.render.samplesPerPatch = 512;
        const Surface s = test::wavy(scene, 0.4, 8);
        CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
        const Image img = r.render(s);
        const double flux = img.sum() * scene.receiver.pixelAreaMm2();
        const double expected = scene.material.reflectance * scene.light.irradianceWPerMm2 *
                                scene.surface.aperture.areaMm2();
        EXPECT_NEAR(flux, expected, 1e-5 * expected) << surfaceKindName(kind);
        EXPECT_NEAR(r.incidentFluxW(s.heightsMm().data()), expected / scene.material.reflectance,
                    1e-5 * expected);
    }
}

TEST(SurfaceKinds, SurfaceFilesRoundTrip) {
    const std::string dir = ::testing::TempDir();
    for (auto [kind, shading] : {std::pair{SurfaceKind::Mesh, Shading::Smooth},
                                 std::pair{SurfaceKind::Facets, Shading::Flat}}) {
        const Surface s = surfaceOf(kind, shading, 4, 3, 6);
        const std::string path = dir + "/surface_" + surfaceKindName(kind) + ".json";
        saveSurface(s, path);
        const Surface back = loadSurface(path);
        EXPECT_EQ(back.kind(), kind);
        EXPECT_EQ(back.grid().shading, shading);
        EXPECT_EQ(back.nx(), 4);
        EXPECT_EQ(back.ny(), 3);
        EXPECT_EQ(back.heightsMm(), s.heightsMm());
    }
}

TEST(SurfaceKinds, SceneReadsEachKindAndRefusesAMismatchedFile) {
    auto scene = [](const std::string& surface) {
        return nlohmann::json::parse(R"({"version": 1, "light": {"type": "directional",
            "direction": [0, 0, -1], "irradiance": 0.01},
            "surface": )" + surface + R"(, "material": {"type": "reflective"},
            "receiver": {"z": 50, "x": [-20, 20], "y": [-20, 20], "resolution": [16, 16]}})");
    };
    const std::string ap = R"("aperture": {"x": [-10, 10], "y": [-10, 10]})";
    const LoadedScene mesh = parseScene(
        scene(R"({"type": "mesh", "vertices": [5, 4], "shading": "smooth", )" + ap + "}"),
        "s.json");
    EXPECT_EQ(mesh.scene.surface.kind, SurfaceKind::Mesh);
    EXPECT_EQ(mesh.scene.surface.shading, Shading::Smooth);
    EXPECT_EQ(mesh.scene.surface.nx, 5);
    const LoadedScene facets =
        parseScene(scene(R"({"type": "facets", "facets": [3, 2], )" + ap + "}"), "s.json");
    EXPECT_EQ(facets.scene.surface.kind, SurfaceKind::Facets);
    EXPECT_EQ(makeInitialSurface(facets.scene.surface).controlCount(), 18);
    // A mesh's grid is "vertices": "control_points" is another kind's key.
    auto refused = [&](const std::string& surface, const std::string& pointer) {
        try {
            parseScene(scene(surface), "s.json");
            ADD_FAILURE() << surface;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(pointer), std::string::npos) << e.what();
        }
    };
    refused(R"({"type": "mesh", "control_points": [5, 5], )" + ap + "}", "/surface");
    refused(R"({"type": "mesh", "vertices": [1, 5], )" + ap + "}", "/surface/vertices/0");
    refused(R"({"type": "mesh", "vertices": [5, 5], "shading": "phong", )" + ap + "}",
            "/surface/shading");
    refused(R"({"type": "facets", "facets": [0, 5], )" + ap + "}", "/surface/facets/0");
    // A facet grid's file given to a mesh scene: the type names the mismatch.
    const Surface f = surfaceOf(SurfaceKind::Facets, Shading::Flat, 5, 4, 1);
    try {
        checkSurfaceFitsScene(f, mesh.scene, "f.json");
        ADD_FAILURE();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("/type"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace caustic
