#include "caustic/manufacturability.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace caustic {

namespace {

double radiusOf(double curvaturePerMm) {
    return curvaturePerMm > 0 ? 1 / curvaturePerMm : std::numeric_limits<double>::infinity();
}

// JSON has no infinity: an unbounded radius is null.
nlohmann::json finiteOrNull(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::string fmt(const char* f, double a) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, a);
    return buf;
}

std::string at(double x, double y) {
    char buf[80];
    std::snprintf(buf, sizeof buf, "(%.4g, %.4g) mm", x, y);
    return buf;
}

const char* sideName(int side) {
    return side < 0 ? "below" : "above";
}

}  // namespace

ManufacturabilityReport assessPart(const Surface& s, const SurfaceAnalysis& a, const PartSpec& part,
                                   const ExportOptions& o) {
    ManufacturabilityReport r;
    r.nx = s.nx();
    r.ny = s.ny();
    r.aperture = s.aperture();
    r.pitchXMm = s.grid().hxMm;
    r.pitchYMm = s.grid().hyMm;
    r.part = part;
    r.analysis = a;
    r.volumeMm3 = partVolumeMm3(s, a, part);
    r.minThicknessLimitMm = o.minThicknessMm;
    r.maxSlopeLimitDeg = o.maxSlopeDeg;
    r.toolRadiusMm = o.toolRadiusMm;
    // The tool works the face from its free side: valleys seen from there bend towards it.
    const SurfaceExtreme& free = part.side < 0 ? a.maxCurvatureUp : a.maxCurvatureDown;
    const SurfaceExtreme& material = part.side < 0 ? a.maxCurvatureDown : a.maxCurvatureUp;
    r.minConcaveRadiusMm = radiusOf(free.value);
    r.minConcaveXMm = free.xMm;
    r.minConcaveYMm = free.yMm;
    // A shell's back is the face moved t towards the material: where the face curves
    // towards the material with radius rho, the back is concave (seen from behind) with
    // radius rho - t.
    if (part.back == BackKind::Shell)
        r.backMinConcaveRadiusMm = radiusOf(material.value) - part.thicknessMm;

    if (part.minThicknessMm < o.minThicknessMm)
        r.warnings.push_back("the part is " + fmt("%.4g", part.minThicknessMm) +
                             " mm thick at its thinnest, below the minimum thickness of " +
                             fmt("%.4g", o.minThicknessMm) + " mm");
    if (a.maxSlopeDeg.value > o.maxSlopeDeg)
        r.warnings.push_back("the face slopes " + fmt("%.3g", a.maxSlopeDeg.value) + " deg at " +
                             at(a.maxSlopeDeg.xMm, a.maxSlopeDeg.yMm) + ", steeper than " +
                             fmt("%.3g", o.maxSlopeDeg) + " deg");
    if (o.toolRadiusMm) {
        if (*o.toolRadiusMm > r.minConcaveRadiusMm)
            r.warnings.push_back("a ball-end mill of radius " + fmt("%.4g", *o.toolRadiusMm) +
                                 " mm gouges the face: its smallest concave radius is " +
                                 fmt("%.4g", r.minConcaveRadiusMm) + " mm at " +
                                 at(r.minConcaveXMm, r.minConcaveYMm));
        if (r.backMinConcaveRadiusMm && *o.toolRadiusMm > *r.backMinConcaveRadiusMm)
            r.warnings.push_back("a ball-end mill of radius " + fmt("%.4g", *o.toolRadiusMm) +
                                 " mm gouges the shell's back: its smallest concave radius is " +
                                 fmt("%.4g", *r.backMinConcaveRadiusMm) + " mm at " +
                                 at(material.xMm, material.yMm));
    }
    return r;
}

void addFileWarnings(ManufacturabilityReport* r) {
    if (r->mesh) {
        const MeshReport& m = *r->mesh;
        if (m.maxDeviationMm > m.chordToleranceMm)
            r->warnings.push_back("the mesh deviates " + fmt("%.3g", m.maxDeviationMm) +
                                  " mm from the exact part, more than the chord tolerance of " +
                                  fmt("%.3g", m.chordToleranceMm) + " mm");
        if (!m.topology.closedManifold() || m.topology.euler() != 2)
            r->warnings.push_back("the mesh is not a closed 2-manifold of genus 0");
    }
    if (r->brep && !r->brep->valid)
        r->warnings.push_back("OpenCASCADE reports the B-rep as invalid (BRepCheck_Analyzer)");
}

nlohmann::json toJson(const ManufacturabilityReport& r) {
    using nlohmann::json;
    const SurfaceAnalysis& a = r.analysis;
    const PartSpec& p = r.part;
    json j;
    j["surface"] = {
        {"control_points", {r.nx, r.ny}},
        {"pitch_mm", {r.pitchXMm, r.pitchYMm}},
        {"aperture_mm",
         {{"x", {r.aperture.x0Mm, r.aperture.x1Mm}}, {"y", {r.aperture.y0Mm, r.aperture.y1Mm}}}},
        {"area_mm2", a.areaMm2}};
    j["part"] = {{"kind", p.kind()},
                 {"material", p.material == MaterialType::Refractive ? "refractive" : "reflective"},
                 {"material_side", sideName(p.side)},
                 {"back", toString(p.back)},
                 {"thickness_mm", p.thicknessMm},
                 {"back_plane_z_mm", p.back == BackKind::Flat ? json(p.backZMm) : json(nullptr)},
                 {"volume_mm3", r.volumeMm3},
                 {"brep_holds", p.solidInBrep ? "solid" : "face"}};
    j["height_range_mm"] = {a.zMin.value, a.zMax.value};
    j["thickness_mm"] = {{"min", p.minThicknessMm},
                         {"max", p.maxThicknessMm},
                         {"along", p.back == BackKind::Flat ? "z" : "normal"},
                         {"limit", r.minThicknessLimitMm},
                         {"ok", p.minThicknessMm >= r.minThicknessLimitMm}};
    j["max_slope_deg"] = {{"value", a.maxSlopeDeg.value},
                          {"at_mm", {a.maxSlopeDeg.xMm, a.maxSlopeDeg.yMm}},
                          {"limit", r.maxSlopeLimitDeg},
                          {"ok", a.maxSlopeDeg.value <= r.maxSlopeLimitDeg}};
    json concave = {
        {"value", finiteOrNull(r.minConcaveRadiusMm)},
        {"at_mm", std::isfinite(r.minConcaveRadiusMm) ? json{r.minConcaveXMm, r.minConcaveYMm}
                                                      : json(nullptr)},
        {"tool_radius", r.toolRadiusMm ? json(*r.toolRadiusMm) : json(nullptr)},
        {"ok", !r.toolRadiusMm || *r.toolRadiusMm <= r.minConcaveRadiusMm}};
    if (r.backMinConcaveRadiusMm) concave["back_value"] = finiteOrNull(*r.backMinConcaveRadiusMm);
    j["min_concave_radius_mm"] = concave;
    j["analysis"] = {{"samples", a.samples}, {"height_accuracy_mm", a.sampleBoundMm}};
    if (r.mesh) {
        const MeshReport& m = *r.mesh;
        j["mesh"] = {{"chord_tolerance_mm", m.chordToleranceMm},
                     {"max_deviation_mm", m.maxDeviationMm},
                     {"face_deviation_bound_mm", m.faceBoundMm},
                     {"ok", m.maxDeviationMm <= m.chordToleranceMm},
                     {"grid", {m.gridColumns, m.gridRows}},
                     {"triangles", m.triangles},
                     {"vertices", m.vertices},
                     {"boundary_edges", m.topology.boundaryHalfedges},
                     {"non_manifold_vertices", m.topology.nonManifoldVertices},
                     {"euler_characteristic", m.topology.euler()},
                     {"volume_mm3", m.volumeMm3},
                     {"min_triangle_area_mm2", m.minTriangleAreaMm2}};
    } else {
        j["mesh"] = nullptr;
    }
    if (r.brep) {
        const BrepSummary& b = *r.brep;
        j["brep"] = {{"valid", b.valid},          {"solids", b.solids},
                     {"shells", b.shells},        {"faces", b.faces},
                     {"free_edges", b.freeEdges}, {"volume_mm3", finiteOrNull(b.volumeMm3)}};
    } else {
        j["brep"] = nullptr;
    }
    json files = json::object();
    auto file = [&](const char* k, const std::string& v) {
        if (!v.empty()) files[k] = v;
    };
    file("step", r.files.step);
    file("iges", r.files.iges);
    file("stl", r.files.stl);
    file("obj", r.files.obj);
    file("ply", r.files.ply);
    file("report", r.files.report);
    j["files"] = files;
    j["product_name"] = r.productName;
    json t = {{"analysis", r.secondsAnalysis}, {"total", r.secondsTotal}};
    if (r.mesh) {
        t["mesh"] = r.mesh->secondsBuild;
        t["mesh_files"] = r.mesh->secondsWrite;
    }
    if (r.brep) {
        t["brep"] = r.brep->secondsBuild;
        t["step"] = r.brep->secondsStep;
        t["iges"] = r.brep->secondsIges;
    }
    j["seconds"] = t;
    j["warnings"] = r.warnings;
    return j;
}

std::string toText(const ManufacturabilityReport& r) {
    const SurfaceAnalysis& a = r.analysis;
    const PartSpec& p = r.part;
    std::ostringstream os;
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "part         %s, material %s the face, %s back, thickness %.6g mm; "
                  "volume %.8g mm^3\n",
                  p.kind(), sideName(p.side), toString(p.back), p.thicknessMm, r.volumeMm3);
    os << buf;
    std::snprintf(buf, sizeof buf, "heights      [%.6g, %.6g] mm (range %.6g mm)\n", a.zMin.value,
                  a.zMax.value, a.zMax.value - a.zMin.value);
    os << buf;
    std::snprintf(buf, sizeof buf, "thickness    %.6g to %.6g mm along %s (minimum %.4g mm)%s\n",
                  p.minThicknessMm, p.maxThicknessMm, p.back == BackKind::Flat ? "z" : "the normal",
                  r.minThicknessLimitMm, p.minThicknessMm >= r.minThicknessLimitMm ? "" : "  !");
    os << buf;
    std::snprintf(buf, sizeof buf, "slope        at most %.4g deg at %s (limit %.4g deg)%s\n",
                  a.maxSlopeDeg.value, at(a.maxSlopeDeg.xMm, a.maxSlopeDeg.yMm).c_str(),
                  r.maxSlopeLimitDeg, a.maxSlopeDeg.value <= r.maxSlopeLimitDeg ? "" : "  !");
    os << buf;
    if (std::isfinite(r.minConcaveRadiusMm))
        std::snprintf(buf, sizeof buf, "concave      smallest radius %.6g mm at %s",
                      r.minConcaveRadiusMm, at(r.minConcaveXMm, r.minConcaveYMm).c_str());
    else
        std::snprintf(buf, sizeof buf, "concave      nowhere (any ball-end radius fits)");
    os << buf;
    if (r.backMinConcaveRadiusMm) {
        if (std::isfinite(*r.backMinConcaveRadiusMm))
            std::snprintf(buf, sizeof buf, "; back %.6g mm", *r.backMinConcaveRadiusMm);
        else
            std::snprintf(buf, sizeof buf, "; back nowhere");
        os << buf;
    }
    if (r.toolRadiusMm) {
        std::snprintf(buf, sizeof buf, "; tool radius %.4g mm", *r.toolRadiusMm);
        os << buf;
    }
    os << "\n";
    if (r.mesh) {
        const MeshReport& m = *r.mesh;
        std::snprintf(buf, sizeof buf,
                      "mesh         %lld triangles, deviation %.3g mm measured (face bound %.3g "
                      "mm, tolerance %.3g mm); %s\n",
                      m.triangles, m.maxDeviationMm, m.faceBoundMm, m.chordToleranceMm,
                      m.topology.closedManifold() && m.topology.euler() == 2
                          ? "closed 2-manifold"
                          : "NOT a closed 2-manifold");
        os << buf;
    }
    if (r.brep) {
        const BrepSummary& b = *r.brep;
        std::snprintf(buf, sizeof buf, "b-rep        %s: %d face(s), %d solid(s)%s\n",
                      b.valid ? "valid" : "INVALID", b.faces, b.solids,
                      std::isfinite(b.volumeMm3)
                          ? (", volume " + fmt("%.8g", b.volumeMm3) + " mm^3").c_str()
                          : "");
        os << buf;
    }
    for (const std::string& w : r.warnings) os << "warning      " << w << "\n";
    return os.str();
}

}  // namespace caustic
