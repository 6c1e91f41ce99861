// The part as OpenCASCADE geometry. Include only from OpenCASCADE translation units:
// OCCT's Handle macro breaks OpenMesh's headers (mesh_export.h is the other side).
//
// The exact conversion (docs/cad-export.md): our uniform, unclamped cubic B-spline is an
// OCCT Geom_BSplineSurface with the same poles (pole (i, j) at the Greville point
// (x0 + (i-1) hx, y0 + (j-1) hy), height c_ij; the first index runs along U = x), the
// knots x0 + (k-3) hx (all of multiplicity 1) and degree 3 in both directions. Its
// parametric domain [t_3, t_nx] x [t_3, t_ny] is the aperture and u = x, v = y exactly.
// Geom_BSplineSurface::Segment over that domain then inserts knots (Boehm's algorithm) up
// to multiplicity 4 at the ends: the clamped form every CAD system reads, the same nx x ny
// poles, the same surface (no approximation; only rounding, ~1e-14 mm).
#pragma once

#include <Geom_BSplineSurface.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Shape.hxx>

#include "caustic/faceted_part.h"
#include "caustic/part.h"
#include "caustic/scene/surface.h"

namespace caustic {

// The clamped, exact OCCT form of a B-spline surface (kind BSpline; checked: a mesh's or a
// facet grid's parameters are no control heights).
Handle(Geom_BSplineSurface) toOcctSurface(const Surface& surface);

// The face spanning the aperture, its normal pointing up (+z). B-spline surfaces only.
TopoDS_Face makeFreeformFace(const Surface& surface);

// The part: the face alone unless part.solidInBrep; else the closed, valid solid
//  - Flat: the face, planar side walls (the face's boundary curves lie in the planes
//    x = x0, x1, y = y0, y1) and the back plane, sewn, then oriented outward;
//  - Shell: BRepOffsetAPI_MakeThickSolid's simple offset of the face towards the material.
TopoDS_Shape makePartShape(const Surface& surface, const PartSpec& part);

// The faceted B-rep of a mesh or facet part (faceted_part.h): one planar face per polygon
// (each top triangle or facet, each wall, the back) on its own plane, neighbouring faces
// sharing one edge (built once, so no sewing tolerance is involved). `solid`: the closed,
// valid, outward solid; otherwise the open shell of the top faces and the step walls.
TopoDS_Shape makeFacetedShape(const FacetedPart& part, bool solid);

// Removes OCCT's console printer (it prints transfer statistics to stdout).
void silenceOcct();

}  // namespace caustic
