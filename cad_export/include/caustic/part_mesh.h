// The closed triangle mesh of a part (part.h), as plain arrays: the freeform face on the
// tessellation grid (tessellation.h), the back (a flat plane, or the offset face on the same
// grid) and the side walls, sharing vertices along every seam. Triangles are counter-
// clockwise seen from outside. No mesh library is needed to build or measure it;
// mesh_export.h checks its topology and writes it through OpenMesh.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "caustic/base/vec.h"
#include "caustic/part.h"
#include "caustic/scene/surface.h"
#include "caustic/tessellation.h"

namespace caustic {

struct PartMesh {
    std::vector<Vec3d> verticesMm;
    std::vector<std::array<std::int32_t, 3>> triangles;
    TessellationGrid grid;  // of the freeform face
    // Largest distance between the mesh and the exact part, measured at 7 points of every
    // curved triangle (edge midpoints, centroid, three interior points) against the exact
    // point of the same parameters: each sample is an upper bound on its distance to the
    // surface. Planar faces (flat back, flat walls) are exact.
    double maxDeviationMm = 0;
    double faceBoundMm = 0;  // proven bound on the freeform face's deviation (grid.boundMm)
    double volumeMm3 = 0;    // enclosed volume (divergence theorem); > 0: outward
    double minTriangleAreaMm2 = 0;
    int refinements = 0;  // extra refinement rounds a shell's back or walls needed
    int wallRows = 1;     // rows of triangles across a side wall
};

// Triangles the part's mesh has for a grid (to refuse too fine a tolerance up front).
long long partMeshTriangles(const TessellationGrid& grid, BackKind back, int wallRows = 1);

// Builds the mesh within tolMm of the exact part. A shell's back and walls are measured and
// the grid refined until they too are within tolMm. Raises InputError (naming
// "chord_tolerance") when the mesh would exceed maxTriangles.
PartMesh buildPartMesh(const Surface& surface, const PartSpec& part, double tolMm,
                       long long maxTriangles);

// Signed volume sum p0 . (p1 x p2) / 6 of a closed mesh.
double meshVolumeMm3(const std::vector<Vec3d>& vertices,
                     const std::vector<std::array<std::int32_t, 3>>& triangles);

}  // namespace caustic
