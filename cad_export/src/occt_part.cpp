// An OpenCASCADE translation unit: no OpenMesh header may be included here.
#include "caustic/occt_part.h"

#include <BRepBuilderAPI_MakeEdge.hxx>
#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRepBuilderAPI_MakePolygon.hxx>
#include <BRepBuilderAPI_MakeSolid.hxx>
#include <BRepBuilderAPI_MakeVertex.hxx>
#include <BRepBuilderAPI_MakeWire.hxx>
#include <BRepBuilderAPI_Sewing.hxx>
#include <BRepCheck_Analyzer.hxx>
#include <BRepOffsetAPI_MakeThickSolid.hxx>
#include <BRep_Tool.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Message_PrinterOStream.hxx>
#include <ShapeFix_Solid.hxx>
#include <TColStd_Array1OfInteger.hxx>
#include <TColStd_Array1OfReal.hxx>
#include <TColgp_Array2OfPnt.hxx>
#include <TopExp.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Shell.hxx>
#include <TopoDS_Vertex.hxx>
#include <TopoDS_Wire.hxx>

#include "caustic/base/error.h"

namespace caustic {

namespace {

// OCCT's default tolerance for the built shapes (1e-7 mm, what STEP files declare).
constexpr double kShapeTolMm = 1e-7;
// Sewing joins edges closer than this; ours coincide up to rounding.
constexpr double kSewTolMm = 1e-6;

// Knots t_k = x0 + (k-3) h, k = 0..n+3, computed from the aperture's ends so that the
// domain ends t_3 = x0 and t_n = x1 are exact.
TColStd_Array1OfReal uniformKnots(double x0, double x1, int n) {
    TColStd_Array1OfReal k(1, n + 4);
    for (int m = 1; m <= n + 4; ++m) k(m) = x0 + (x1 - x0) * double(m - 4) / double(n - 3);
    k(4) = x0;
    k(n + 1) = x1;
    return k;
}

TopoDS_Shape flatSolid(const TopoDS_Face& face, double backZMm) {
    BRepBuilderAPI_Sewing sew(kSewTolMm);
    sew.Add(face);
    // A wall below (or above) each boundary edge: edge, vertical line, back line, vertical
    // line back. The boundary curves are iso-curves u = x0, x1 / v = y0, y1, which lie in
    // vertical planes because x(u) = u and y(v) = v, so every wall is planar.
    std::vector<gp_Pnt> corners;
    for (TopExp_Explorer e(face, TopAbs_EDGE); e.More(); e.Next()) {
        const TopoDS_Edge edge = TopoDS::Edge(e.Current());
        TopoDS_Vertex v1, v2;
        TopExp::Vertices(edge, v1, v2, true);
        const gp_Pnt p1 = BRep_Tool::Pnt(v1), p2 = BRep_Tool::Pnt(v2);
        const gp_Pnt q1(p1.X(), p1.Y(), backZMm), q2(p2.X(), p2.Y(), backZMm);
        const TopoDS_Vertex w1 = BRepBuilderAPI_MakeVertex(q1), w2 = BRepBuilderAPI_MakeVertex(q2);
        BRepBuilderAPI_MakeWire wire(edge, BRepBuilderAPI_MakeEdge(v2, w2),
                                     BRepBuilderAPI_MakeEdge(w2, w1),
                                     BRepBuilderAPI_MakeEdge(w1, v1));
        CAUSTIC_CHECK(wire.IsDone());
        BRepBuilderAPI_MakeFace wall(wire.Wire(), /*OnlyPlane=*/true);
        CAUSTIC_CHECK(wall.IsDone());
        sew.Add(wall.Face());
        corners.push_back(q1);
    }
    CAUSTIC_CHECK_EQ(corners.size(), std::size_t(4));
    BRepBuilderAPI_MakePolygon back(corners[0], corners[1], corners[2], corners[3], true);
    BRepBuilderAPI_MakeFace backFace(back.Wire(), true);
    CAUSTIC_CHECK(backFace.IsDone());
    sew.Add(backFace.Face());
    sew.Perform();
    CAUSTIC_CHECK_EQ(sew.NbFreeEdges(), 0);
    CAUSTIC_CHECK_EQ(sew.NbMultipleEdges(), 0);
    const TopoDS_Shape sewn = sew.SewedShape();
    CAUSTIC_CHECK(sewn.ShapeType() == TopAbs_SHELL);
    BRepBuilderAPI_MakeSolid solid(TopoDS::Shell(sewn));
    CAUSTIC_CHECK(solid.IsDone());
    // Orients the shell outward (the volume comes out positive).
    ShapeFix_Solid fix(solid.Solid());
    fix.Perform();
    return fix.Solid();
}

}  // namespace

void silenceOcct() {
    static const bool once = [] {
        Message::DefaultMessenger()->RemovePrinters(STANDARD_TYPE(Message_PrinterOStream));
        return true;
    }();
    (void)once;
}

Handle(Geom_BSplineSurface) toOcctSurface(const Surface& s) {
    CAUSTIC_CHECK(s.kind() == SurfaceKind::BSpline);
    const int nx = s.nx(), ny = s.ny();
    const SurfaceGrid& g = s.grid();
    TColgp_Array2OfPnt poles(1, nx, 1, ny);
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
            poles(i + 1, j + 1) = gp_Pnt(g.controlXMm(i), g.controlYMm(j), s.heightMm(i, j));
    const TColStd_Array1OfReal ku = uniformKnots(s.aperture().x0Mm, s.aperture().x1Mm, nx);
    const TColStd_Array1OfReal kv = uniformKnots(s.aperture().y0Mm, s.aperture().y1Mm, ny);
    TColStd_Array1OfInteger mu(1, nx + 4), mv(1, ny + 4);
    mu.Init(1);
    mv.Init(1);
    Handle(Geom_BSplineSurface) surf = new Geom_BSplineSurface(poles, ku, kv, mu, mv, 3, 3);
    double u1, u2, v1, v2;
    surf->Bounds(u1, u2, v1, v2);
    surf->Segment(u1, u2, v1, v2);
    CAUSTIC_CHECK_EQ(surf->NbUPoles(), nx);
    CAUSTIC_CHECK_EQ(surf->NbVPoles(), ny);
    return surf;
}

TopoDS_Face makeFreeformFace(const Surface& s) {
    silenceOcct();
    BRepBuilderAPI_MakeFace face(toOcctSurface(s), kShapeTolMm);
    CAUSTIC_CHECK(face.IsDone());
    return face.Face();
}

TopoDS_Shape makePartShape(const Surface& s, const PartSpec& part) {
    const TopoDS_Face face = makeFreeformFace(s);
    if (!part.solidInBrep) return face;
    TopoDS_Shape shape;
    if (part.back == BackKind::Flat) {
        shape = flatSolid(face, part.backZMm);
    } else {
        // The face's normal points up, so a positive offset moves it up.
        BRepOffsetAPI_MakeThickSolid thick;
        thick.MakeThickSolidBySimple(face, part.side * part.thicknessMm);
        thick.Build();
        CAUSTIC_CHECK(thick.IsDone());
        shape = thick.Shape();
    }
    CAUSTIC_CHECK(BRepCheck_Analyzer(shape).IsValid());
    return shape;
}

}  // namespace caustic
