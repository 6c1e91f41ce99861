// Mesh and facet parts: the design's own triangles or facets on top, vertical walls, a flat
// back; closed 2-manifolds (every edge shared by exactly two triangles, in opposite
// directions) with the analytic volume, also after a round trip through the files; admesh
// agrees. Steps that change sign along an edge, corners with four heights and saddle
// corners are built on purpose.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <regex>
#include <set>

#include "cad_fixtures.h"
#include "caustic/faceted_part.h"
#include "caustic/mesh_export.h"
#include "caustic/part.h"
#include "caustic/surface_analysis.h"

namespace caustic {
namespace {

struct Built {
    SurfaceAnalysis analysis;
    PartSpec part;
    FacetedPart faceted;
    PartMesh mesh;
};

// The water scene (material below the face) or, `above`, glass on the light's side.
Scene sceneOf(const Surface& s, bool above) {
    Scene sc = test::sceneFor(s, test::waterScene().scene);
    if (above) {
        sc.material.ior = 1.0;
        sc.material.iorOutside = 1.5;
    }
    return sc;
}

Built build(const Surface& s, bool above, double thicknessMm) {
    Built b;
    b.analysis = analyseSurface(s, 1e-3);
    ExportOptions o;
    o.thicknessMm = thicknessMm;
    b.part = resolvePart(sceneOf(s, above), b.analysis, o);
    b.faceted = buildFacetedPart(s, b.part);
    b.mesh = facetedPartMesh(b.faceted);
    return b;
}

double analyticVolume(const Surface& s, const PartSpec& p) {
    return test::analyticVolume(s, p.backZMm, p.side);
}

// Every undirected edge is used by exactly two triangles, once in each direction; no
// triangle is degenerate. Returns the number of edges.
long long expectClosedOriented(const PartMesh& m, const std::string& what) {
    std::map<std::pair<int, int>, int> directed;
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
    long long edges = 0;
    for (const auto& [e, n] : directed) {
        EXPECT_EQ(n, 1) << what << ": edge " << e.first << "-" << e.second << " used " << n
                        << " times in one direction";
        const auto back = directed.find({e.second, e.first});
        EXPECT_TRUE(back != directed.end() && back->second == 1)
            << what << ": edge " << e.first << "-" << e.second << " not shared";
        if (e.first < e.second) ++edges;
    }
    EXPECT_GT(m.minTriangleAreaMm2, 1e-9) << what;
    const MeshTopology t = meshTopology(m);
    EXPECT_EQ(t.rejectedFaces, 0) << what;
    EXPECT_EQ(t.boundaryHalfedges, 0) << what;
    EXPECT_EQ(t.nonManifoldVertices, 0) << what;
    EXPECT_EQ(t.euler(), 2) << what;
    return edges;
}

// Every polygon is planar (on the plane of its normal) and its normal is a unit vector.
void expectPlanar(const FacetedPart& f, const std::string& what) {
    for (const PlanarFace& face : f.faces) {
        EXPECT_NEAR(length(face.normal), 1, 1e-12) << what;
        const Vec3d& o = f.verticesMm[face.vertices[0]];
        for (std::int32_t v : face.vertices)
            EXPECT_NEAR(dot(f.verticesMm[v] - o, face.normal), 0, 1e-9) << what;
    }
}

TEST(CadFaceted, MeshTopIsTheDesignsTrianglesOnAClosedPart) {
    const Surface s = test::noisyMesh();
    for (const bool above : {false, true}) {
        const std::string what = above ? "material above" : "material below";
        const Built b = build(s, above, 5);
        const int quads = (s.nx() - 1) * (s.ny() - 1);
        EXPECT_EQ(b.faceted.topFaces, 2 * quads) << what;
        EXPECT_EQ(b.faceted.stepWalls, 0) << what;
        EXPECT_EQ(b.faceted.sideWalls, 2 * (s.nx() - 1 + s.ny() - 1)) << what;
        // Top face 2q is quad q's lower triangle {00, 10, 01}, 2q + 1 its upper {11, 01, 10},
        // each vertex exactly the design's (up to the order a material above reverses).
        for (int q = 0; q < quads; ++q) {
            const int i = q % (s.nx() - 1), j = q / (s.nx() - 1);
            const int corners[2][3][2] = {{{0, 0}, {1, 0}, {0, 1}}, {{1, 1}, {0, 1}, {1, 0}}};
            for (int half = 0; half < 2; ++half) {
                const PlanarFace& f = b.faceted.faces[2 * q + half];
                ASSERT_EQ(f.role, FaceRole::Top);
                ASSERT_EQ(f.vertices.size(), 3u);
                std::set<std::array<double, 3>> got, want;
                for (std::int32_t v : f.vertices) {
                    const Vec3d& p = b.faceted.verticesMm[v];
                    got.insert({p.x, p.y, p.z});
                }
                for (const auto& c : corners[half]) {
                    const int a = i + c[0], bb = j + c[1];
                    want.insert(
                        {s.grid().controlXMm(a), s.grid().controlYMm(bb), s.heightMm(a, bb)});
                }
                for (auto g = got.begin(), w = want.begin(); g != got.end(); ++g, ++w)
                    for (int k = 0; k < 3; ++k) EXPECT_NEAR((*g)[k], (*w)[k], 1e-12) << what;
                // Outward: up when the material is below.
                EXPECT_EQ(f.normal.z > 0, !above) << what;
            }
        }
        expectPlanar(b.faceted, what);
        const long long edges = expectClosedOriented(b.mesh, what);
        // V - E + F = 2 for the triangles alone, too.
        EXPECT_EQ(static_cast<long long>(b.mesh.verticesMm.size()) - edges +
                      static_cast<long long>(b.mesh.triangles.size()),
                  2);
        // One triangle per design triangle on top: the mesh's triangles are 2 per quad, two
        // per side-wall segment and the back's fan, nothing else.
        EXPECT_EQ(b.mesh.triangles.size(),
                  std::size_t(2 * quads + 2 * b.faceted.sideWalls + b.faceted.sideWalls));
        const double exact = analyticVolume(s, b.part);
        EXPECT_GT(exact, 0);
        EXPECT_NEAR(b.faceted.volumeMm3, exact, 1e-12 * exact) << what;
        EXPECT_NEAR(b.mesh.volumeMm3, exact, 1e-12 * exact) << what;
        EXPECT_NEAR(partVolumeMm3(s, b.analysis, b.part), exact, 1e-12 * exact) << what;
        std::printf(
            "[ figures  ] mesh 9 x 7, %s: %zu triangles, volume %.9g mm^3 (analytic "
            "%.9g)\n",
            what.c_str(), b.mesh.triangles.size(), b.mesh.volumeMm3, exact);
    }
}

TEST(CadFaceted, FacetPartIsClosedWhereStepsChangeSignAndAtSaddles) {
    const Surface s = test::randomFacets();
    const std::size_t n = std::size_t(s.nx()) * s.ny();
    for (const bool above : {false, true}) {
        const std::string what = above ? "material above" : "material below";
        const Built b = build(s, above, 6);
        const FacetedPart& f = b.faceted;
        EXPECT_EQ(f.topFaces, static_cast<long long>(n)) << what;
        // The random grid has all three on purpose.
        EXPECT_GT(f.crossings, 0) << what;
        EXPECT_GT(f.saddleCorners, 0) << what;
        EXPECT_GT(f.stepWalls, 0) << what;
        // Every top vertex lies on its facet's own plane (the design's).
        for (std::size_t k = 0; k < n; ++k) {
            const int i = static_cast<int>(k) % s.nx(), j = static_cast<int>(k) / s.nx();
            const double x0 = s.aperture().x0Mm + i * s.grid().hxMm;
            const double y0 = s.aperture().y0Mm + j * s.grid().hyMm;
            for (std::int32_t v : f.faces[k].vertices) {
                const Vec3d& p = f.verticesMm[v];
                const double u = (p.x - x0) / s.grid().hxMm, w = (p.y - y0) / s.grid().hyMm;
                const double z = s.heightsMm()[k] + s.heightsMm()[n + k] * (u - 0.5) +
                                 s.heightsMm()[2 * n + k] * (w - 0.5);
                EXPECT_NEAR(p.z, z, 1e-9) << what << " facet " << k;
                EXPECT_EQ(f.faces[k].role, FaceRole::Top);
            }
        }
        expectPlanar(f, what);
        expectClosedOriented(b.mesh, what);
        // The analytic volume, less what the saddle reliefs remove (a few um^3 here).
        const double exact = analyticVolume(s, b.part);
        EXPECT_GT(f.reliefVolumeMm3, 0) << what;
        EXPECT_LT(f.reliefVolumeMm3,
                  double(f.saddleCorners) * f.saddleReliefMm * f.saddleReliefMm * 10)
            << what;
        EXPECT_NEAR(f.volumeMm3, exact - f.reliefVolumeMm3, 1e-11 * exact) << what;
        EXPECT_NEAR(b.mesh.volumeMm3, exact - f.reliefVolumeMm3, 1e-11 * exact) << what;
        EXPECT_NEAR(b.mesh.volumeMm3, exact, 1e-6 * exact) << what;
        std::printf(
            "[ figures  ] facets 6 x 5, %s: %zu triangles, %lld step walls (%lld split), "
            "%lld saddles (relief %.3g mm, %.3g mm^3), volume %.9g mm^3 (analytic %.9g, "
            "%.1e)\n",
            what.c_str(), b.mesh.triangles.size(), f.stepWalls, f.crossings, f.saddleCorners,
            f.saddleReliefMm, f.reliefVolumeMm3, b.mesh.volumeMm3, exact,
            (b.mesh.volumeMm3 - exact) / exact);
    }
}

// Flat facets (no rises) of a 2 x 2 grid over [-1, 1]^2 with these heights (SW, SE, NW, NE).
Surface flatFacets(double sw, double se, double nw, double ne) {
    return Surface(SurfaceKind::Facets, Shading::Flat, {-1, 1, -1, 1}, 2, 2,
                   {sw, se, nw, ne, 0, 0, 0, 0, 0, 0, 0, 0});
}

// The heights of the part's vertices on the vertical line through (x, y).
std::vector<double> heightsAt(const FacetedPart& f, double x, double y) {
    std::vector<double> z;
    for (const Vec3d& p : f.verticesMm)
        if (p.x == x && p.y == y) z.push_back(p.z);
    std::sort(z.begin(), z.end());
    return z;
}

TEST(CadFaceted, FourHeightsAtACornerSplitItsVerticalEdge) {
    // Around the centre the heights fall 4, 3, 1, 2 (NE, NW, SW, SE): no saddle. The vertical
    // line there has a vertex at each height, and each wall through it uses every vertex in
    // its range (the wall between NE and SE spans 2 to 4 and passes 3).
    const Surface s = flatFacets(1, 2, 3, 4);
    const Built b = build(s, false, 6);
    EXPECT_EQ(b.faceted.saddleCorners, 0);
    EXPECT_EQ(b.faceted.crossings, 0);
    EXPECT_EQ(heightsAt(b.faceted, 0, 0), (std::vector<double>{1, 2, 3, 4}));
    for (const PlanarFace& face : b.faceted.faces) {
        std::vector<double> z;
        for (std::int32_t v : face.vertices) {
            const Vec3d& p = b.faceted.verticesMm[v];
            if (p.x == 0 && p.y == 0) z.push_back(p.z);
        }
        if (z.size() < 2) continue;
        std::sort(z.begin(), z.end());
        for (double h : {1.0, 2.0, 3.0, 4.0}) {
            if (h > z.front() && h < z.back()) {
                EXPECT_TRUE(std::count(z.begin(), z.end(), h) == 1)
                    << "a wall through the centre skips the vertex at " << h;
            }
        }
    }
    expectClosedOriented(b.mesh, "four heights");
    EXPECT_NEAR(b.mesh.volumeMm3, analyticVolume(s, b.part), 1e-12 * b.mesh.volumeMm3);
}

TEST(CadFaceted, SaddleCornerIsRelievedToATwoManifold) {
    // NE 5 and SW 4 stand above NW 1 and SE 2: between heights 2 and 4 the solid would touch
    // itself along the centre line. The lower high facet (SW) gives a triangle of legs delta
    // to the higher low one (SE): delta^2 / 2 times (4 - 2) leaves.
    for (const bool above : {false, true}) {
        const std::string what = above ? "material above" : "material below";
        const Surface s = flatFacets(4, 2, 1, 5);
        const Built b = build(s, above, 8);
        const FacetedPart& f = b.faceted;
        ASSERT_EQ(f.saddleCorners, 1) << what;
        EXPECT_NEAR(f.saddleReliefMm, 1e-3, 1e-15) << what;  // pitch / 1000
        EXPECT_NEAR(f.reliefVolumeMm3, f.saddleReliefMm * f.saddleReliefMm, 1e-15) << what;
        // Seen from below (material above) the highs are NW and SE; the relief is the same
        // size: the lower (SE, -2) gives to the higher low (SW, -4).
        expectClosedOriented(b.mesh, what);
        const double exact = analyticVolume(s, b.part) - f.reliefVolumeMm3;
        EXPECT_NEAR(b.mesh.volumeMm3, exact, 1e-12 * exact) << what;
        // The centre line keeps the three heights around it; the relieved facet has left it.
        EXPECT_EQ(heightsAt(f, 0, 0).size(), 3u) << what;
    }
}

TEST(CadFaceted, TwistedStepIsSplitWhereTheFacetsCross) {
    // Left facet flat at 0, right facet rising 2 mm along y through 0 at its centre: along
    // their shared edge x = 0 the step is -1 at y = -1 and +1 at y = 1, so the wall is two
    // triangles meeting at (0, 0, 0).
    const Surface s(SurfaceKind::Facets, Shading::Flat, {-1, 1, -1, 1}, 2, 1, {0, 0, 0, 0, 0, 2});
    const Built b = build(s, false, 4);
    EXPECT_EQ(b.faceted.crossings, 1);
    EXPECT_EQ(b.faceted.stepWalls, 2);
    EXPECT_EQ(heightsAt(b.faceted, 0, 0), (std::vector<double>{0}));
    for (const PlanarFace& face : b.faceted.faces) {
        if (face.role == FaceRole::Step) {
            EXPECT_EQ(face.vertices.size(), 3u);
        }
    }
    expectClosedOriented(b.mesh, "twisted step");
    EXPECT_NEAR(b.mesh.volumeMm3, analyticVolume(s, b.part), 1e-12 * b.mesh.volumeMm3);
}

// "Label : value" from admesh's report (the first number after the label).
double admeshValue(const std::string& out, const std::string& label) {
    const std::regex re(label + R"(\s*:\s*(-?[0-9.]+))");
    std::smatch m;
    if (!std::regex_search(out, m, re)) return NAN;
    return std::stod(m[1]);
}

TEST(CadFaceted, FilesReadBackClosedAndAdmeshFindsThemClean) {
    ASSERT_STRNE(CAUSTIC_ADMESH, "") << "admesh not found: install it (scripts/install-deps.sh)";
    const auto dir = test::freshDir();
    const struct {
        const char* name;
        Surface surface;
        bool above;
    } cases[] = {{"mesh", test::noisyMesh(), false},
                 {"mesh above", test::noisyMesh(), true},
                 {"facets", test::randomFacets(), false},
                 {"facets above", test::randomFacets(), true}};
    for (const auto& c : cases) {
        const Built b = build(c.surface, c.above, 6);
        const double exact = analyticVolume(c.surface, b.part);
        for (const char* file : {"part.stl", "ascii.stl", "part.obj", "part.ply"}) {
            const std::string path = (dir / file).string(), f = file;
            writeMeshFiles(b.mesh, f.ends_with(".stl") ? path : "", f == "ascii.stl",
                           f.ends_with(".obj") ? path : "", f.ends_with(".ply") ? path : "");
            std::vector<Vec3d> v;
            std::vector<std::array<std::int32_t, 3>> t;
            const MeshTopology top = readMeshFile(path, &v, &t);
            // Read back by position (OpenMesh merges coincident STL vertices): the same
            // closed 2-manifold, no vertex lost to single precision.
            EXPECT_EQ(top.vertices, static_cast<long long>(b.mesh.verticesMm.size()))
                << c.name << " " << file;
            EXPECT_EQ(top.faces, static_cast<long long>(b.mesh.triangles.size()))
                << c.name << " " << file;
            EXPECT_TRUE(top.closedManifold()) << c.name << " " << file;
            EXPECT_EQ(top.euler(), 2) << c.name << " " << file;
            EXPECT_NEAR(meshVolumeMm3(v, t), exact, 1e-6 * exact) << c.name << " " << file;
        }
        const std::string stl = (dir / "part.stl").string();
        const test::Run r = test::runCommand(std::string(CAUSTIC_ADMESH) + " " + stl, dir);
        ASSERT_EQ(r.code, 0) << r.err;
        for (const char* zero :
             {"Facets with 1 disconnected edge", "Facets with 2 disconnected edges",
              "Facets with 3 disconnected edges", "Total disconnected facets", "Degenerate facets",
              "Edges fixed", "Facets removed", "Facets added", "Facets reversed", "Backwards edges",
              "Normals fixed"})
            EXPECT_EQ(admeshValue(r.out, zero), 0) << c.name << ": " << zero << "\n" << r.out;
        EXPECT_EQ(admeshValue(r.out, "Number of parts"), 1) << c.name;
        EXPECT_NEAR(admeshValue(r.out, "Volume"), exact, 1e-6 * exact) << c.name << "\n" << r.out;
        std::printf(
            "[ figures  ] admesh %-12s: %g facets, %g parts, %g degenerate, %g edges "
            "fixed, %g backwards, volume %.6f (analytic %.6f) mm^3\n",
            c.name, admeshValue(r.out, "Number of facets"), admeshValue(r.out, "Number of parts"),
            admeshValue(r.out, "Degenerate facets"), admeshValue(r.out, "Edges fixed"),
            admeshValue(r.out, "Backwards edges"), admeshValue(r.out, "Volume"), exact);
    }
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace caustic
