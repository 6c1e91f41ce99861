#include "caustic/manufacturability.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "caustic/base/error.h"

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
    r.kind = s.kind();
    r.shading = s.grid().shading;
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
    r.chordToleranceMm = o.chordToleranceMm;
    r.minConcaveRadiusMm = std::numeric_limits<double>::infinity();

    if (part.minThicknessMm < o.minThicknessMm)
        r.warnings.push_back("the part is " + fmt("%.4g", part.minThicknessMm) +
                             " mm thick at its thinnest, below the minimum thickness of " +
                             fmt("%.4g", o.minThicknessMm) + " mm");
    const char* piece = s.kind() == SurfaceKind::Mesh     ? "a triangle of the face"
                        : s.kind() == SurfaceKind::Facets ? "a facet"
                                                          : "the face";
    if (a.maxSlopeDeg.value > o.maxSlopeDeg)
        r.warnings.push_back(std::string(piece) + " slopes " + fmt("%.3g", a.maxSlopeDeg.value) +
                             " deg at " + at(a.maxSlopeDeg.xMm, a.maxSlopeDeg.yMm) +
                             ", steeper than " + fmt("%.3g", o.maxSlopeDeg) + " deg");

    if (s.kind() == SurfaceKind::Mesh) {
        r.checks = {"thickness_mm", "max_slope_deg", "creases"};
        CAUSTIC_CHECK(a.creases.has_value());
        const CreaseAnalysis& c = *a.creases;
        CreaseCheck k;
        k.edges = c.edges;
        k.maxDeg = c.maxDeg;
        // The tool works from the free side: valleys seen from there are concave to it.
        k.maxConcaveDeg = part.side < 0 ? c.maxValleyUpDeg : c.maxValleyDownDeg;
        k.concaveCreases = part.side < 0 ? c.valleysUp : c.valleysDown;
        if (o.toolRadiusMm) {
            // The ball touching both planes sits r / cos(theta / 2) from the crease.
            const double half = 0.5 * k.maxConcaveDeg.value * kPi / 180;
            k.uncutMm = *o.toolRadiusMm * (1 / std::cos(half) - 1);
            if (*k.uncutMm > o.chordToleranceMm)
                r.warnings.push_back(
                    "a ball-end mill of radius " + fmt("%.4g", *o.toolRadiusMm) +
                    " mm cannot cut the mesh's concave creases sharp: in the sharpest, " +
                    fmt("%.3g", k.maxConcaveDeg.value) + " deg at " +
                    at(k.maxConcaveDeg.xMm, k.maxConcaveDeg.yMm) + ", it leaves " +
                    fmt("%.3g", *k.uncutMm) + " mm (chord tolerance " +
                    fmt("%.3g", o.chordToleranceMm) + " mm; " + std::to_string(k.concaveCreases) +
                    " concave creases in all)");
        }
        r.creases = k;
        return r;
    }
    if (s.kind() == SurfaceKind::Facets) {
        r.checks = {"thickness_mm", "max_slope_deg", "facet_steps", "inside_corners",
                    "facet_size_mm"};
        if (o.toolRadiusMm &&
            (r.pitchXMm < 2 * *o.toolRadiusMm || r.pitchYMm < 2 * *o.toolRadiusMm)) {
            r.facetsNarrowerThanTool = static_cast<long long>(r.nx) * r.ny;
            r.warnings.push_back("the facets (" + fmt("%.4g", r.pitchXMm) + " x " +
                                 fmt("%.4g", r.pitchYMm) +
                                 " mm) are narrower than the tool's diameter of " +
                                 fmt("%.4g", 2 * *o.toolRadiusMm) +
                                 " mm: a ball-end mill cannot reach the floor of a facet "
                                 "lower than its neighbours");
        }
        return r;
    }

    r.checks = {"thickness_mm", "max_slope_deg", "min_concave_radius_mm"};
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

void addFacetedPart(ManufacturabilityReport* r, const FacetedPart& f) {
    if (r->kind != SurfaceKind::Facets) return;
    CAUSTIC_CHECK(r->analysis.steps.has_value());
    StepCheck k;
    k.sharedEdges = r->analysis.steps->sharedEdges;
    k.maxStepMm = r->analysis.steps->maxStepMm;
    k.walls = f.stepWalls;
    k.crossings = f.crossings;
    k.footLengthMm = f.stepFootLengthMm;
    k.saddleCorners = f.saddleCorners;
    k.saddleReliefMm = f.saddleReliefMm;
    k.reliefVolumeMm3 = f.reliefVolumeMm3;
    k.mergeToleranceMm = f.mergeToleranceMm;
    r->steps = k;
    r->volumeMm3 -= f.reliefVolumeMm3;
    if (r->toolRadiusMm && k.walls > 0)
        r->warnings.push_back("a ball-end mill of radius " + fmt("%.4g", *r->toolRadiusMm) +
                              " mm leaves a fillet of that radius in the inside corner at the "
                              "foot of each of the " +
                              std::to_string(k.walls) + " facet steps (" +
                              fmt("%.4g", k.footLengthMm) +
                              " mm in all): the steps cannot be milled sharp");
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
        {"kind", surfaceKindName(r.kind)},
        {gridKeyName(r.kind), {r.nx, r.ny}},
        {"pitch_mm", {r.pitchXMm, r.pitchYMm}},
        {"aperture_mm",
         {{"x", {r.aperture.x0Mm, r.aperture.x1Mm}}, {"y", {r.aperture.y0Mm, r.aperture.y1Mm}}}},
        {"area_mm2", a.areaMm2}};
    if (r.kind == SurfaceKind::Mesh) j["surface"]["shading"] = shadingName(r.shading);
    j["checks"] = r.checks;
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
    const json tool = r.toolRadiusMm ? json(*r.toolRadiusMm) : json(nullptr);
    auto point = [](const SurfaceExtreme& e) { return json{e.xMm, e.yMm}; };
    if (r.kind == SurfaceKind::BSpline) {
        json concave = {
            {"value", finiteOrNull(r.minConcaveRadiusMm)},
            {"at_mm", std::isfinite(r.minConcaveRadiusMm) ? json{r.minConcaveXMm, r.minConcaveYMm}
                                                          : json(nullptr)},
            {"tool_radius", tool},
            {"ok", !r.toolRadiusMm || *r.toolRadiusMm <= r.minConcaveRadiusMm}};
        if (r.backMinConcaveRadiusMm)
            concave["back_value"] = finiteOrNull(*r.backMinConcaveRadiusMm);
        j["min_concave_radius_mm"] = concave;
    } else {
        j["min_concave_radius_mm"] = nullptr;  // planar pieces: no curvature
    }
    if (r.creases) {
        const CreaseCheck& c = *r.creases;
        const bool concave = c.concaveCreases > 0;
        j["creases"] = {{"edges", c.edges},
                        {"max_deg", c.maxDeg.value},
                        {"at_mm", point(c.maxDeg)},
                        {"max_concave_deg", c.maxConcaveDeg.value},
                        {"concave_at_mm", concave ? point(c.maxConcaveDeg) : json(nullptr)},
                        {"concave_creases", c.concaveCreases},
                        {"tool_radius", tool},
                        {"uncut_mm", c.uncutMm ? json(*c.uncutMm) : json(nullptr)},
                        {"limit_mm", r.chordToleranceMm},
                        {"ok", !c.uncutMm || *c.uncutMm <= r.chordToleranceMm}};
    }
    if (r.kind == SurfaceKind::Facets) {
        json steps = nullptr, corners = nullptr;
        if (r.steps) {
            const StepCheck& k = *r.steps;
            steps = {{"shared_edges", k.sharedEdges},
                     {"max_mm", k.maxStepMm.value},
                     {"at_mm", point(k.maxStepMm)},
                     {"walls", k.walls},
                     {"split_where_sign_changes", k.crossings},
                     {"saddle_corners", k.saddleCorners},
                     {"saddle_relief_mm", k.saddleReliefMm},
                     {"relief_volume_mm3", k.reliefVolumeMm3},
                     {"merge_tolerance_mm", k.mergeToleranceMm}};
            corners = {{"count", k.walls},
                       {"foot_length_mm", k.footLengthMm},
                       {"fillet_radius_mm", tool},
                       {"limitation",
                        "a ball-end mill leaves a fillet of its radius in the "
                        "inside corner at the foot of every step"},
                       {"ok", !r.toolRadiusMm || k.walls == 0}};
        }
        j["facet_steps"] = steps;
        j["inside_corners"] = corners;
        j["facet_size_mm"] = {
            {"value", {r.pitchXMm, r.pitchYMm}},
            {"tool_diameter", r.toolRadiusMm ? json(2 * *r.toolRadiusMm) : json(nullptr)},
            {"narrower_than_tool", r.facetsNarrowerThanTool},
            {"ok", r.facetsNarrowerThanTool == 0}};
    }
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
    if (r.kind != SurfaceKind::BSpline) {
        std::snprintf(buf, sizeof buf, "surface      %s, %d x %d %s%s\n", surfaceKindName(r.kind),
                      r.nx, r.ny, gridKeyName(r.kind),
                      r.kind == SurfaceKind::Mesh
                          ? (std::string(" (") + shadingName(r.shading) + " shading)").c_str()
                          : "");
        os << buf;
    }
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
    if (r.kind == SurfaceKind::BSpline) {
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
    }
    if (r.creases) {
        const CreaseCheck& c = *r.creases;
        std::snprintf(buf, sizeof buf, "creases      sharpest %.4g deg at %s; ", c.maxDeg.value,
                      at(c.maxDeg.xMm, c.maxDeg.yMm).c_str());
        os << buf;
        if (c.concaveCreases > 0)
            std::snprintf(buf, sizeof buf, "sharpest concave %.4g deg at %s (%lld of %lld)",
                          c.maxConcaveDeg.value,
                          at(c.maxConcaveDeg.xMm, c.maxConcaveDeg.yMm).c_str(), c.concaveCreases,
                          c.edges);
        else
            std::snprintf(buf, sizeof buf, "none concave");
        os << buf;
        if (c.uncutMm) {
            std::snprintf(buf, sizeof buf, "; tool radius %.4g mm leaves %.3g mm in it%s",
                          *r.toolRadiusMm, *c.uncutMm,
                          *c.uncutMm <= r.chordToleranceMm ? "" : "  !");
            os << buf;
        }
        os << "\n";
    }
    if (r.steps) {
        const StepCheck& k = *r.steps;
        std::snprintf(buf, sizeof buf,
                      "steps        largest %.6g mm at %s; %lld step walls (%lld split where "
                      "the step changes sign), %lld saddle corners relieved (%.3g mm, %.3g "
                      "mm^3)\n",
                      k.maxStepMm.value, at(k.maxStepMm.xMm, k.maxStepMm.yMm).c_str(), k.walls,
                      k.crossings, k.saddleCorners, k.saddleReliefMm, k.reliefVolumeMm3);
        os << buf;
        if (r.toolRadiusMm)
            std::snprintf(buf, sizeof buf,
                          "corners      a tool of radius %.4g mm leaves that fillet at the "
                          "foot of every step (%.6g mm in all)%s\n",
                          *r.toolRadiusMm, k.footLengthMm, k.walls > 0 ? "  !" : "");
        else
            std::snprintf(buf, sizeof buf,
                          "corners      a ball-end mill leaves a fillet of its radius at the "
                          "foot of every step (%.6g mm in all)\n",
                          k.footLengthMm);
        os << buf;
    }
    if (r.kind == SurfaceKind::Facets) {
        std::snprintf(buf, sizeof buf, "facets       %d x %d of %.4g x %.4g mm%s\n", r.nx, r.ny,
                      r.pitchXMm, r.pitchYMm,
                      r.facetsNarrowerThanTool > 0 ? ", narrower than the tool  !" : "");
        os << buf;
    }
    if (r.mesh) {
        const MeshReport& m = *r.mesh;
        const char* closed = m.topology.closedManifold() && m.topology.euler() == 2
                                 ? "closed 2-manifold"
                                 : "NOT a closed 2-manifold";
        if (r.kind == SurfaceKind::BSpline)
            std::snprintf(buf, sizeof buf,
                          "mesh         %lld triangles, deviation %.3g mm measured (face bound "
                          "%.3g mm, tolerance %.3g mm); %s\n",
                          m.triangles, m.maxDeviationMm, m.faceBoundMm, m.chordToleranceMm, closed);
        else
            std::snprintf(buf, sizeof buf,
                          "mesh         %lld triangles of the part's planar faces (exact); %s\n",
                          m.triangles, closed);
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
