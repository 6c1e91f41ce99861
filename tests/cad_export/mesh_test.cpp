// Meshes: closed, outward, within the chord tolerance of the exact part, and the same after
// a round trip through every file format; admesh agrees.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <regex>

#include "cad_fixtures.h"
#include "caustic/mesh_export.h"
#include "caustic/part.h"
#include "caustic/part_mesh.h"
#include "caustic/surface_analysis.h"

namespace caustic {
namespace {

struct Case {
    const char* name;
    Surface surface;
    Scene scene;
    std::optional<BackKind> back;
    double thicknessMm;
};

std::vector<Case> cases() {
    Scene above = test::waterScene().scene;
    above.material.ior = 1.0;  // glass on the light's side: the blank lies above the face
    above.material.iorOutside = 1.5;
    return {{"lens blank", test::waterSurface(), test::waterScene().scene, {}, 6},
            {"blank above", test::waterSurface(), above, {}, 5},
            {"mirror shell", test::reflectorSurface(), test::reflectorScene().scene, {}, 3},
            {"mirror block", test::reflectorSurface(), test::reflectorScene().scene, BackKind::Flat,
             16}};
}

struct Built {
    SurfaceAnalysis analysis;
    PartSpec part;
    PartMesh mesh;
};

Built buildCase(const Case& c, double tolMm) {
    Built b;
    b.analysis = analyseSurface(c.surface, tolMm);
    ExportOptions o;
    o.solid = true;
    o.back = c.back;
    o.thicknessMm = c.thicknessMm;
    b.part = resolvePart(c.scene, b.analysis, o);
    b.mesh = buildPartMesh(c.surface, b.part, tolMm, 50'000'000);
    return b;
}

// Largest |mesh - surface| over random points of the face, found independently of the
// mesher's own samples: locate the grid cell, interpolate its triangle, compare with z.
double faceDeviation(const Surface& s, const PartMesh& m, int samples) {
    const auto& xs = m.grid.xsMm;
    const auto& ys = m.grid.ysMm;
    const std::size_t nx = xs.size();
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> ux(xs.front(), xs.back()), uy(ys.front(), ys.back());
    double worst = 0;
    for (int k = 0; k < samples; ++k) {
        const double x = ux(rng), y = uy(rng);
        const std::size_t i = std::min<std::size_t>(
            std::upper_bound(xs.begin(), xs.end(), x) - xs.begin() - 1, nx - 2);
        const std::size_t j = std::min<std::size_t>(
            std::upper_bound(ys.begin(), ys.end(), y) - ys.begin() - 1, ys.size() - 2);
        // Face vertices come first, row by row (x fastest).
        auto z = [&](std::size_t a, std::size_t b) { return m.verticesMm[b * nx + a].z; };
        const double a = (x - xs[i]) / (xs[i + 1] - xs[i]), b = (y - ys[j]) / (ys[j + 1] - ys[j]);
        const double lin =
            a >= b ? z(i, j) + a * (z(i + 1, j) - z(i, j)) + b * (z(i + 1, j + 1) - z(i + 1, j))
                   : z(i, j) + b * (z(i, j + 1) - z(i, j)) + a * (z(i + 1, j + 1) - z(i, j + 1));
        worst = std::max(worst, std::fabs(lin - s.heightAt(x, y)));
    }
    return worst;
}

TEST(CadMesh, PartMeshIsAClosedOutwardManifoldWithinTheTolerance) {
    const double tol = 1e-3;
    for (const Case& c : cases()) {
        const Built b = buildCase(c, tol);
        const MeshTopology t = meshTopology(b.mesh);
        EXPECT_EQ(t.rejectedFaces, 0) << c.name;
        EXPECT_EQ(t.boundaryHalfedges, 0) << c.name;
        EXPECT_EQ(t.nonManifoldVertices, 0) << c.name;
        EXPECT_EQ(t.euler(), 2) << c.name;
        EXPECT_GT(b.mesh.minTriangleAreaMm2, 1e-6) << c.name;
        EXPECT_LE(b.mesh.maxDeviationMm, tol) << c.name;
        EXPECT_LE(b.mesh.faceBoundMm, tol) << c.name;
        EXPECT_LE(faceDeviation(c.surface, b.mesh, 200000), b.mesh.faceBoundMm) << c.name;
        // Outward (positive) and, since every curved point is within tol of the part, the
        // volume is within tol times the curved area of the exact one.
        const double exact = partVolumeMm3(c.surface, b.analysis, b.part);
        const double curved = b.part.back == BackKind::Flat
                                  ? b.analysis.areaMm2
                                  : 2.2 * b.analysis.areaMm2;  // face, back and walls
        EXPECT_GT(b.mesh.volumeMm3, 0) << c.name;
        EXPECT_NEAR(b.mesh.volumeMm3, exact, tol * curved) << c.name;
    }
}

TEST(CadMesh, ShellBackAndWallsAreMeasuredAndRefinedToo) {
    // A strongly curved mirror with a thick shell: the back and walls need more than the
    // face's grid; the mesher refines until the measurement meets the tolerance.
    const Case c{
        "deep shell", test::paraboloid(20, 10, 15, 0), test::reflectorScene().scene, {}, 8};
    for (const double tol : {1e-2, 1e-3}) {
        const Built b = buildCase(c, tol);
        EXPECT_LE(b.mesh.maxDeviationMm, tol) << tol;
        EXPECT_GT(b.mesh.wallRows, 1) << tol;
        EXPECT_TRUE(meshTopology(b.mesh).closedManifold());
        EXPECT_NEAR(b.mesh.volumeMm3, partVolumeMm3(c.surface, b.analysis, b.part),
                    tol * 2.5 * b.analysis.areaMm2);
    }
}

TEST(CadMesh, FilesReadBackAsTheSameClosedMesh) {
    const auto dir = test::freshDir();
    const Built b = buildCase(cases()[2], 1e-2);
    const struct {
        const char* file;
        bool ascii;
    } files[] = {
        {"part.stl", false}, {"ascii.stl", true}, {"part.obj", false}, {"part.ply", false}};
    for (const auto& f : files) {
        const std::string path = (dir / f.file).string();
        if (std::string(f.file).ends_with(".stl"))
            writeMeshFiles(b.mesh, path, f.ascii, "", "");
        else if (std::string(f.file).ends_with(".obj"))
            writeMeshFiles(b.mesh, "", false, path, "");
        else
            writeMeshFiles(b.mesh, "", false, "", path);
        std::vector<Vec3d> v;
        std::vector<std::array<std::int32_t, 3>> t;
        const MeshTopology top = readMeshFile(path, &v, &t);
        EXPECT_EQ(top.vertices, static_cast<long long>(b.mesh.verticesMm.size())) << f.file;
        EXPECT_EQ(top.faces, static_cast<long long>(b.mesh.triangles.size())) << f.file;
        EXPECT_EQ(top.boundaryHalfedges, 0) << f.file;
        EXPECT_EQ(top.euler(), 2) << f.file;
        // Single precision: the volume agrees to float rounding of the coordinates.
        EXPECT_NEAR(meshVolumeMm3(v, t), b.mesh.volumeMm3, 1e-6 * b.mesh.volumeMm3) << f.file;
    }
    // Only the four files: every temporary was renamed or removed.
    EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir),
                            std::filesystem::directory_iterator()),
              4);
    std::filesystem::remove_all(dir);
}

// "Label : value" from admesh's report (the first number after the label).
double admeshValue(const std::string& out, const std::string& label) {
    const std::regex re(label + R"(\s*:\s*(-?[0-9.]+))");
    std::smatch m;
    if (!std::regex_search(out, m, re)) return NAN;
    return std::stod(m[1]);
}

TEST(CadMesh, AdmeshFindsNoOpenEdgesNoDegenerateFacetsAndTheVolume) {
    ASSERT_STRNE(CAUSTIC_ADMESH, "") << "admesh not found: install it (scripts/install-deps.sh)";
    const auto dir = test::freshDir();
    for (const Case& c : cases()) {
        const Built b = buildCase(c, 1e-3);
        const std::string stl = (dir / "part.stl").string();
        writeMeshFiles(b.mesh, stl, false, "", "");
        const test::Run r = test::runCommand(std::string(CAUSTIC_ADMESH) + " " + stl, dir);
        ASSERT_EQ(r.code, 0) << r.err;
        for (const char* zero :
             {"Facets with 1 disconnected edge", "Facets with 2 disconnected edges",
              "Facets with 3 disconnected edges", "Total disconnected facets", "Degenerate facets",
              "Edges fixed", "Facets removed", "Facets added", "Facets reversed",
              "Backwards edges"})
            EXPECT_EQ(admeshValue(r.out, zero), 0) << c.name << ": " << zero << "\n" << r.out;
        EXPECT_EQ(admeshValue(r.out, "Number of parts"), 1) << c.name;
        const double exact = partVolumeMm3(c.surface, b.analysis, b.part);
        EXPECT_NEAR(admeshValue(r.out, "Volume"), exact, 1e-3 * 2.2 * b.analysis.areaMm2)
            << c.name << "\n"
            << r.out;
    }
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace caustic
