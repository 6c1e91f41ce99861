// The part that is made from a surface: which side of the freeform face the material lies
// on, what closes it behind, and how thick it is. Decided from the scene (docs/cad-export.md):
//  - refractor: the material is the denser medium (the larger of ior and ior_outside), on the
//    receiver's side when ior > ior_outside and on the light's side otherwise;
//  - reflector: the material lies behind the mirror, on the side away from the light.
#pragma once

#include "caustic/export_options.h"
#include "caustic/scene/scene.h"
#include "caustic/scene/surface.h"
#include "caustic/surface_analysis.h"

namespace caustic {

struct PartSpec {
    MaterialType material = MaterialType::Refractive;
    bool solidInBrep = false;  // STEP/IGES hold the solid (else the face alone)
    BackKind back = BackKind::Flat;
    int side = -1;              // -1: the material lies below the face (towards -z), +1: above
    double thicknessMm = 0;     // Flat: along z, back plane to farthest face point; Shell: normal
    double backZMm = 0;         // Flat: the back plane z = backZMm
    double minThicknessMm = 0;  // thinnest point (Flat: along z; Shell: = thicknessMm)
    double maxThicknessMm = 0;
    const char* kind() const;  // "lens blank", "mirror block", "mirror shell"
};

// Which side of the face the material lies on (-1 below, +1 above).
int materialSide(const Scene& scene, const SurfaceAnalysis& analysis);

// Resolves the part. Raises InputError (naming options.thicknessFile/thicknessKey) when the
// thickness would cut through the surface: a flat back closer than the face's height range,
// or a shell thicker than the smallest radius of curvature on the material side (its back
// would fold through itself); and (naming options.backFile/backKey) when a shell is asked
// of a mesh or a facet grid.
PartSpec resolvePart(const Scene& scene, const SurfaceAnalysis& analysis,
                     const ExportOptions& options);

// Exact volume of the part (mm^3): the height integral for a flat back, Steiner's formula
// for a shell. For a facet grid, the design's: the exported part may give up a little at
// saddle corners (faceted_part.h, reliefVolumeMm3).
double partVolumeMm3(const Surface& surface, const SurfaceAnalysis& analysis, const PartSpec& part);

}  // namespace caustic
