// Google Benchmark target for CAD export (docs/cad-export.md, "Measured"): the surface
// analysis, our mesher and OpenCASCADE's BRepMesh (the peer) at the same 1 um chord
// tolerance, and the STEP/IGES and STL writers, on two 64 x 64 surfaces. Counters:
// triangles and the measured deviation (um) of the freeform face. An OpenCASCADE
// translation unit: no OpenMesh header here.
#include <benchmark/benchmark.h>

#include <BRepMesh_IncrementalMesh.hxx>
#include <BRep_Tool.hxx>
#include <Geom_BSplineSurface.hxx>
#include <Poly_Triangulation.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <cmath>
#include <filesystem>

#include "bench_scenes.h"
#include "caustic/brep_export.h"
#include "caustic/mesh_export.h"
#include "caustic/occt_part.h"
#include "caustic/part_mesh.h"
#include "caustic/scene/scene_io.h"

namespace caustic::bench {
namespace {

constexpr double kTolMm = 1e-3;

struct Case {
    Surface surface;
    Scene scene;
    SurfaceAnalysis analysis;
    PartSpec part;
};

// water64: samples/water/ripple64_surface.json as a lens blank; reflector64: the render
// benchmark's 64 x 64 mirror (paraboloid plus 0.05 mm seeded noise) as a 3 mm shell.
Case makeCase(int which) {
    Case c;
    if (which == 0) {
        const std::string dir = std::string(CAUSTIC_SOURCE_DIR) + "/samples/water/";
        c.scene = loadScene(dir + "scene64.json").scene;
        c.surface = loadSurface(dir + "ripple64_surface.json");
    } else {
        c.scene = reflectorScene();
        c.surface = wavySurface(c.scene, 0.05, 7);
    }
    c.analysis = analyseSurface(c.surface, kTolMm);
    ExportOptions o;
    o.solid = true;
    o.thicknessMm = which == 0 ? 7.0 : 3.0;
    c.part = resolvePart(c.scene, c.analysis, o);
    return c;
}

const Case& cached(int which) {
    static const Case cases[2] = {makeCase(0), makeCase(1)};
    return cases[which];
}

// Largest vertical distance between the freeform face's triangles and the surface, at the
// same 7 points per triangle our mesher measures (an upper bound on the true distance).
double occtFaceDeviation(const TopoDS_Shape& shape, const Surface& s) {
    static const double kBary[7][3] = {{0.5, 0.5, 0},
                                       {0, 0.5, 0.5},
                                       {0.5, 0, 0.5},
                                       {1.0 / 3, 1.0 / 3, 1.0 / 3},
                                       {2.0 / 3, 1.0 / 6, 1.0 / 6},
                                       {1.0 / 6, 2.0 / 3, 1.0 / 6},
                                       {1.0 / 6, 1.0 / 6, 2.0 / 3}};
    double worst = 0;
    for (TopExp_Explorer e(shape, TopAbs_FACE); e.More(); e.Next()) {
        const TopoDS_Face f = TopoDS::Face(e.Current());
        const Handle(Geom_BSplineSurface) b =
            Handle(Geom_BSplineSurface)::DownCast(BRep_Tool::Surface(f));
        if (b.IsNull() || b->NbUPoles() != s.nx() || b->NbVPoles() != s.ny()) continue;
        TopLoc_Location loc;
        const Handle(Poly_Triangulation) t = BRep_Tool::Triangulation(f, loc);
        for (int k = 1; k <= t->NbTriangles(); ++k) {
            int n[3];
            t->Triangle(k).Get(n[0], n[1], n[2]);
            for (const auto& w : kBary) {
                gp_XYZ p(0, 0, 0);
                for (int i = 0; i < 3; ++i) p += w[i] * t->Node(n[i]).XYZ();
                worst = std::max(worst, std::fabs(p.Z() - s.heightAt(p.X(), p.Y())));
            }
        }
    }
    return worst;
}

void BM_Analysis(benchmark::State& st, int which) {
    const Case& c = cached(which);
    for (auto _ : st) benchmark::DoNotOptimize(analyseSurface(c.surface, kTolMm));
}

void BM_PartMesh(benchmark::State& st, int which) {
    const Case& c = cached(which);
    PartMesh m;
    for (auto _ : st) m = buildPartMesh(c.surface, c.part, kTolMm, 100'000'000);
    st.counters["triangles"] = double(m.triangles.size());
    st.counters["deviation_um"] = 1e3 * m.maxDeviationMm;
}

void BM_OcctMeshPeer(benchmark::State& st, int which) {
    const Case& c = cached(which);
    silenceOcct();
    TopoDS_Shape shape;
    for (auto _ : st) {
        st.PauseTiming();
        shape = makePartShape(c.surface, c.part);
        st.ResumeTiming();
        BRepMesh_IncrementalMesh mesh(shape, kTolMm, false, 0.5, false);
        benchmark::DoNotOptimize(mesh.IsDone());
    }
    long long triangles = 0;
    for (TopExp_Explorer e(shape, TopAbs_FACE); e.More(); e.Next()) {
        TopLoc_Location loc;
        triangles += BRep_Tool::Triangulation(TopoDS::Face(e.Current()), loc)->NbTriangles();
    }
    st.counters["triangles"] = double(triangles);
    st.counters["deviation_um"] = 1e3 * occtFaceDeviation(shape, c.surface);
}

void BM_StepAndIges(benchmark::State& st, int which) {
    const Case& c = cached(which);
    const auto dir = std::filesystem::temp_directory_path();
    ExportOptions o;
    o.outputs.step = (dir / "caustic_bench.step").string();
    o.outputs.iges = (dir / "caustic_bench.iges").string();
    for (auto _ : st) benchmark::DoNotOptimize(writeBrepFiles(c.surface, c.part, o, "bench"));
    std::filesystem::remove(o.outputs.step);
    std::filesystem::remove(o.outputs.iges);
}

void BM_BinaryStl(benchmark::State& st, int which) {
    const Case& c = cached(which);
    const PartMesh m = buildPartMesh(c.surface, c.part, kTolMm, 100'000'000);
    const std::string path =
        (std::filesystem::temp_directory_path() / "caustic_bench.stl").string();
    for (auto _ : st) writeMeshFiles(m, path, false, "", "");
    st.counters["triangles"] = double(m.triangles.size());
    std::filesystem::remove(path);
}

BENCHMARK_CAPTURE(BM_Analysis, water64, 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PartMesh, water64, 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OcctMeshPeer, water64, 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_StepAndIges, water64, 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BinaryStl, water64, 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Analysis, reflector64, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PartMesh, reflector64, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OcctMeshPeer, reflector64, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_StepAndIges, reflector64, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BinaryStl, reflector64, 1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace caustic::bench

BENCHMARK_MAIN();
