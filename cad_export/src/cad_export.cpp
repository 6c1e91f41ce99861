// The export pipeline. Neither OpenCASCADE nor OpenMesh is included here: each lives in its
// own translation unit behind an interface of plain types (brep_export.h, mesh_export.h).
#include "caustic/cad_export.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "caustic/base/error.h"
#include "caustic/base/file_util.h"
#include "caustic/brep_export.h"
#include "caustic/faceted_part.h"
#include "caustic/mesh_export.h"
#include "caustic/part_mesh.h"
#include "caustic/scene/scene_io.h"

namespace caustic {

namespace {

namespace fs = std::filesystem;

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Every path can be written, mesh paths carry their format's extension, and no two
// outputs share a file.
void checkOutputs(const ExportOutputs& out) {
    const std::pair<const char*, const std::string*> all[] = {
        {"step", &out.step}, {"iges", &out.iges}, {"stl", &out.stl},
        {"obj", &out.obj},   {"ply", &out.ply},   {"report", &out.report}};
    std::map<std::string, const char*> seen;
    for (const auto& [what, path] : all) {
        if (path->empty()) continue;
        const std::string key = fs::absolute(*path).lexically_normal().string();
        if (auto it = seen.find(key); it != seen.end())
            throw InputError(*path, "",
                             std::string("expected different files for the ") + it->second +
                                 " and " + what + " outputs");
        seen[key] = what;
        checkWritable(*path);
    }
    if (!out.stl.empty()) meshFormatOf(out.stl, MeshFormat::Stl);
    if (!out.obj.empty()) meshFormatOf(out.obj, MeshFormat::Obj);
    if (!out.ply.empty()) meshFormatOf(out.ply, MeshFormat::Ply);
}

}  // namespace

void checkExportableSurface(const Surface& s, const std::string& file) {
    // Facets: three blocks of nx*ny, the heights and the rises along x and y (scene_io.h).
    static const char* const kBlocks[] = {"/heights/", "/rise_x/", "/rise_y/"};
    const std::size_t n = std::size_t(s.nx()) * s.ny();
    const std::vector<double>& p = s.heightsMm();
    for (std::size_t k = 0; k < p.size(); ++k) {
        const double h = p[k];
        if (std::isfinite(h) && std::fabs(h) <= kMaxExportHeightMm) continue;
        const std::size_t block = k / n, at = k % n;
        const char* what = block == 0 ? "heights" : "rises";
        const char* where = s.kind() == SurfaceKind::BSpline ? "control point"
                            : s.kind() == SurfaceKind::Mesh  ? "vertex"
                                                             : "facet";
        std::ostringstream os;
        os << "expected finite " << what << " within +-" << kMaxExportHeightMm << " mm, got " << h
           << " at " << where << " (" << at % s.nx() << ", " << at / s.nx() << ")";
        throw InputError(file, kBlocks[std::min<std::size_t>(block, 2)] + std::to_string(at),
                         os.str());
    }
}

ManufacturabilityReport exportSurface(const Surface& surface, const Scene& scene,
                                      const ExportOptions& o) {
    const auto t0 = std::chrono::steady_clock::now();
    // 1. Everything that can be wrong with the input, before any file is touched.
    validateExportOptions(o, "");
    checkExportableSurface(surface, "");
    checkSurfaceFitsScene(surface, scene, "surface");
    checkOutputs(o.outputs);
    auto t = std::chrono::steady_clock::now();
    const SurfaceAnalysis analysis = analyseSurface(surface, o.chordToleranceMm);
    const double secondsAnalysis = secondsSince(t);
    const PartSpec part = resolvePart(scene, analysis, o);
    ManufacturabilityReport report = assessPart(surface, analysis, part, o);
    report.secondsAnalysis = secondsAnalysis;
    report.files = o.outputs;
    report.productName = o.productName.empty() ? "caustic part" : o.productName;

    // A mesh or a facet grid: its part is planar polygons, built once for every file.
    const bool faceted = surface.kind() != SurfaceKind::BSpline;
    FacetedPart facetedPart;
    if (faceted) {
        facetedPart = buildFacetedPart(surface, part);
        addFacetedPart(&report, facetedPart);
    }

    const bool wantMesh =
        !(o.outputs.stl.empty() && o.outputs.obj.empty() && o.outputs.ply.empty());
    PartMesh mesh;
    if (wantMesh) {
        t = std::chrono::steady_clock::now();
        if (faceted) {
            mesh = facetedPartMesh(facetedPart);
            if (static_cast<long long>(mesh.triangles.size()) > o.maxTriangles) {
                std::ostringstream os;
                os << "expected a part of at most " << o.maxTriangles << " triangles; this "
                   << surfaceKindName(surface.kind()) << " surface's has " << mesh.triangles.size();
                throw InputError("", "max_triangles", os.str());
            }
        } else {
            mesh = buildPartMesh(surface, part, o.chordToleranceMm, o.maxTriangles);
        }
        MeshReport m;
        m.chordToleranceMm = o.chordToleranceMm;
        m.maxDeviationMm = mesh.maxDeviationMm;
        m.faceBoundMm = mesh.faceBoundMm;
        m.gridColumns = mesh.grid.columns;
        m.gridRows = mesh.grid.rows;
        m.triangles = static_cast<long long>(mesh.triangles.size());
        m.vertices = static_cast<long long>(mesh.verticesMm.size());
        m.topology = meshTopology(mesh);
        m.volumeMm3 = mesh.volumeMm3;
        m.minTriangleAreaMm2 = mesh.minTriangleAreaMm2;
        m.secondsBuild = secondsSince(t);
        report.mesh = m;
    }

    // 2. The files.
    if (!o.outputs.step.empty() || !o.outputs.iges.empty())
        report.brep = faceted ? writeFacetedBrepFiles(facetedPart, part, o, report.productName)
                              : writeBrepFiles(surface, part, o, report.productName);
    if (wantMesh) {
        t = std::chrono::steady_clock::now();
        writeMeshFiles(mesh, o.outputs.stl, o.asciiStl, o.outputs.obj, o.outputs.ply);
        report.mesh->secondsWrite = secondsSince(t);
    }
    addFileWarnings(&report);
    report.secondsTotal = secondsSince(t0);
    if (!o.outputs.report.empty()) writeFileAtomic(o.outputs.report, toJson(report).dump(2) + "\n");
    return report;
}

}  // namespace caustic
