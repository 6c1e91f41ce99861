// An OpenCASCADE translation unit: no OpenMesh header may be included here.
#include <BRepBuilderAPI_MakeEdge.hxx>
#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRep_Builder.hxx>
#include <BRep_Tool.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Edge.hxx>
#include <TopoDS_Shell.hxx>
#include <TopoDS_Solid.hxx>
#include <TopoDS_Vertex.hxx>
#include <TopoDS_Wire.hxx>
#include <algorithm>
#include <cmath>
#include <gp_Pln.hxx>
#include <unordered_map>

#include "caustic/base/error.h"
#include "caustic/occt_part.h"

namespace caustic {

namespace {

// What STEP files declare (as for the B-spline part).
constexpr double kShapeTolMm = 1e-7;

}  // namespace

TopoDS_Shape makeFacetedShape(const FacetedPart& part, bool solid) {
    silenceOcct();
    BRep_Builder builder;
    const std::vector<Vec3d>& p = part.verticesMm;
    // Each face's plane: its normal, at the mean offset of its vertices. A vertex where two
    // heights closer than the merge tolerance became one (faceted_part.h) lies off the planes
    // of the faces it was moved for, by less than that tolerance: its tolerance (and its
    // edges') covers the distance, as OCCT's tolerant modelling expects. Elsewhere every
    // vertex lies on its planes to rounding.
    std::vector<double> offset(part.faces.size());
    std::vector<double> tolerance(p.size(), kShapeTolMm);
    for (std::size_t k = 0; k < part.faces.size(); ++k) {
        const PlanarFace& f = part.faces[k];
        double sum = 0;
        for (std::int32_t v : f.vertices) sum += dot(p[v], f.normal);
        offset[k] = sum / double(f.vertices.size());
        for (std::int32_t v : f.vertices)
            tolerance[v] = std::max(tolerance[v],
                                    kShapeTolMm + 1.5 * std::fabs(dot(p[v], f.normal) - offset[k]));
    }
    std::vector<TopoDS_Vertex> vertices(p.size());
    auto vertex = [&](std::int32_t i) {
        if (vertices[i].IsNull())
            builder.MakeVertex(vertices[i], gp_Pnt(p[i].x, p[i].y, p[i].z), tolerance[i]);
        return vertices[i];
    };
    // One edge per pair of vertices, stored from the lower index; a face running the other
    // way uses it reversed.
    std::unordered_map<std::uint64_t, TopoDS_Edge> edges;
    auto edge = [&](std::int32_t a, std::int32_t b) {
        const std::int32_t lo = std::min(a, b), hi = std::max(a, b);
        const std::uint64_t key =
            static_cast<std::uint64_t>(lo) << 32 | static_cast<std::uint32_t>(hi);
        auto it = edges.find(key);
        if (it == edges.end()) {
            BRepBuilderAPI_MakeEdge e(vertex(lo), vertex(hi));
            CAUSTIC_CHECK(e.IsDone());
            const double tol = std::max(tolerance[lo], tolerance[hi]);
            if (tol > kShapeTolMm) builder.UpdateEdge(e.Edge(), tol);
            it = edges.emplace(key, e.Edge()).first;
        }
        return a < b ? it->second : TopoDS::Edge(it->second.Reversed());
    };
    TopoDS_Shell shell;
    builder.MakeShell(shell);
    for (std::size_t fi = 0; fi < part.faces.size(); ++fi) {
        const PlanarFace& f = part.faces[fi];
        if (!solid && (f.role == FaceRole::Side || f.role == FaceRole::Back)) continue;
        TopoDS_Wire wire;
        builder.MakeWire(wire);
        const std::size_t n = f.vertices.size();
        for (std::size_t k = 0; k < n; ++k)
            builder.Add(wire, edge(f.vertices[k], f.vertices[(k + 1) % n]));
        wire.Closed(true);
        // The face's own plane, its normal outward: the wire runs counter-clockwise about it.
        const Vec3d& q = p[f.vertices[0]];
        const Vec3d o = q + (offset[fi] - dot(q, f.normal)) * f.normal;
        const gp_Pln plane(gp_Pnt(o.x, o.y, o.z), gp_Dir(f.normal.x, f.normal.y, f.normal.z));
        BRepBuilderAPI_MakeFace face(plane, wire, /*Inside=*/true);
        CAUSTIC_CHECK(face.IsDone());
        builder.Add(shell, face.Face());
    }
    // No pcurves are stored: on a plane OCCT computes them when asked.
    if (!solid) return shell;
    shell.Closed(BRep_Tool::IsClosed(shell));
    CAUSTIC_CHECK(shell.Closed());
    // Every face is outward by construction (its wire runs counter-clockwise about its
    // outward normal): the shell bounds the solid as it is. BRepCheck_Analyzer's verdict and
    // the (positive) volume are the summary's (brep_export.h).
    TopoDS_Solid body;
    builder.MakeSolid(body);
    builder.Add(body, shell);
    return body;
}

}  // namespace caustic
