// STEP and IGES files of a part (in millimetres, with a product name), written atomically.
// This header names no OpenCASCADE type (see occt_part.h for that).
#pragma once

#include <cmath>
#include <string>

#include "caustic/export_options.h"
#include "caustic/faceted_part.h"
#include "caustic/part.h"
#include "caustic/scene/surface.h"

namespace caustic {

// What OpenCASCADE says of the B-rep it wrote.
struct BrepSummary {
    bool valid = false;  // BRepCheck_Analyzer
    int solids = 0, shells = 0, faces = 0;
    long long freeEdges = 0;  // edges bounding one face only (0 for a closed solid)
    // Of a solid with a flat back (OCCT's Gauss-Kronrod integration); NaN for the face alone
    // and for a shell (OCCT cannot integrate its offset face reliably: docs/cad-export.md).
    double volumeMm3 = NAN;
    double secondsBuild = 0, secondsStep = 0, secondsIges = 0;
};

// Builds the B-spline part (occt_part.h) once and writes options.outputs.step and .iges
// (when not empty). STEP: options.stepSchema (AP214IS or AP242DIS), unit MM, product `productName`.
// IGES: unit MM, trimmed faces or a manifold B-rep solid (options.igesMode).
BrepSummary writeBrepFiles(const Surface& surface, const PartSpec& part,
                           const ExportOptions& options, const std::string& productName);

// The same files for the faceted B-rep of a mesh or facet part (occt_part.h,
// makeFacetedShape): the solid when part.solidInBrep, else the open shell of its top faces and
// step walls. IGES auto mode: a B-rep solid for the solid, trimmed faces for the shell.
BrepSummary writeFacetedBrepFiles(const FacetedPart& faceted, const PartSpec& part,
                                  const ExportOptions& options, const std::string& productName);

// Measures a B-spline part without writing it (for the report when no B-rep file is asked
// for).
BrepSummary summarizeBrep(const Surface& surface, const PartSpec& part);

}  // namespace caustic
