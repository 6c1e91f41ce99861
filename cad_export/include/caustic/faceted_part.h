// The part of a mesh or facet surface (surface.h) as planar polygons: the design's own
// triangles or facets on top, vertical walls where neighbouring facets step, vertical side
// walls around the aperture and the flat back (part.h; a shell back is refused for these
// kinds by resolvePart). Plain arrays and no CAD library: facetedPartMesh below triangulates
// the polygons for STL, OBJ and PLY, occt_part.h makes the faceted B-rep of the same
// polygons for STEP and IGES.
//
// How the polygons close up (docs/cad-export.md, "Mesh and facet parts"):
//  - Every polygon vertex is a shared vertex: at each point (x, y) where faces meet, the
//    vertical line through it carries one vertex per distinct height of the faces around it
//    (and of the back, on the aperture's border), so that walls and facets meeting there
//    share every edge. Heights closer than mergeToleranceMm are one vertex.
//  - A wall between two facets whose height difference changes sign along their shared
//    edge (a twisted quad) is split where the two facets cross: two planar triangles.
//  - A saddle corner (the two facets diagonal to each other both higher than the other
//    two, seen from the free side) would make the solid touch itself along a vertical line,
//    which no 2-manifold can describe (four wall faces on one edge). There the lower of the
//    two high facets gives up a right triangle of legs saddleReliefMm at the corner to the
//    higher of its two low neighbours (whose plane is extended over it): the solid is then
//    manifold, and reliefVolumeMm3 is the material that leaves.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "caustic/base/vec.h"
#include "caustic/part.h"
#include "caustic/part_mesh.h"
#include "caustic/scene/surface.h"

namespace caustic {

enum class FaceRole : std::uint8_t {
    Top,   // a mesh triangle or a facet (a facet may carry extra vertices on its edges)
    Step,  // a vertical wall between two neighbouring facets
    Side,  // a vertical wall between the top and the back, along the aperture's border
    Back,  // the flat back plane
};

struct PlanarFace {
    std::vector<std::int32_t> vertices;  // counter-clockwise seen from outside the part
    FaceRole role = FaceRole::Top;
    Vec3d normal{0, 0, 1};  // unit, outward
};

struct FacetedPart {
    std::vector<Vec3d> verticesMm;
    std::vector<PlanarFace> faces;  // the top faces first, in the surface's patch order
    int nx = 0, ny = 0;             // triangles' quads or facets per axis (the patches)
    long long topFaces = 0, stepWalls = 0, sideWalls = 0;
    long long crossings = 0;      // step walls split where the step changes sign
    double stepFootLengthMm = 0;  // total length (along x, y) of the edges with a step wall
    long long saddleCorners = 0;
    double saddleReliefMm = 0;    // the relief triangles' legs
    double reliefVolumeMm3 = 0;   // removed at saddle corners
    double mergeToleranceMm = 0;  // heights closer than this on one vertical line are one
    double volumeMm3 = 0;         // enclosed volume of the polygons (divergence theorem)
};

// The part of a Mesh or Facets surface with a flat back (part.back == Flat; checked).
FacetedPart buildFacetedPart(const Surface& surface, const PartSpec& part);

// The closed triangle mesh of the part: a mesh's top triangles as they are, a facet of four
// corners as two triangles, any other polygon ear-clipped (no degenerate triangle), the back
// fanned from the aperture's centre. The mesh is the exact part (maxDeviationMm = 0).
PartMesh facetedPartMesh(const FacetedPart& part);

}  // namespace caustic
