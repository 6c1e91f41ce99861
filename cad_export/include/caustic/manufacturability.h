// The manufacturability report of an export: what the part is, whether a 3-axis ball-end
// mill can make it, and how closely the files follow the exact surface. Printed by
// `caustic export` and written as JSON (docs/cad-export.md lists every field).
//
// What is checked depends on the surface's kind (`checks` names them by their JSON keys):
//  - B-spline: thickness, slope, the smallest concave radius of curvature against the tool;
//  - mesh: thickness, the steepest triangle, the creases between triangles: a ball-end mill
//    of radius r cannot cut a concave crease sharp, and leaves r (1 / cos(theta / 2) - 1) of
//    material in a crease whose normals turn by theta;
//  - facets: thickness, the steepest facet, the steps between facets (their vertical walls),
//    the inside corner at each step's foot that a ball-end mill leaves as a fillet of its
//    radius (a limitation of milling, reported), and facets narrower than the tool.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "caustic/brep_export.h"
#include "caustic/export_options.h"
#include "caustic/faceted_part.h"
#include "caustic/mesh_export.h"
#include "caustic/part.h"
#include "caustic/surface_analysis.h"

namespace caustic {

struct MeshReport {
    double chordToleranceMm = 0;
    double maxDeviationMm = 0;  // measured (part_mesh.h)
    double faceBoundMm = 0;     // proven for the freeform face (tessellation.h)
    long long gridColumns = 0, gridRows = 0;
    long long triangles = 0, vertices = 0;
    MeshTopology topology;
    double volumeMm3 = 0;
    double minTriangleAreaMm2 = 0;
    double secondsBuild = 0, secondsWrite = 0;
};

// A mesh's creases as the tool sees them (from the part's free side).
struct CreaseCheck {
    long long edges = 0;
    SurfaceExtreme maxDeg;         // the sharpest crease, convex or concave
    SurfaceExtreme maxConcaveDeg;  // the sharpest concave one (value 0: none)
    long long concaveCreases = 0;
    std::optional<double> uncutMm;  // what a ball-end mill leaves in the sharpest concave one
};

// A facet grid's steps as exported (faceted_part.h) and the tool's limits on them.
struct StepCheck {
    long long sharedEdges = 0;
    SurfaceExtreme maxStepMm;
    long long walls = 0, crossings = 0;
    double footLengthMm = 0;  // of the inside corners at the steps' feet
    long long saddleCorners = 0;
    double saddleReliefMm = 0, reliefVolumeMm3 = 0;
    double mergeToleranceMm = 0;
};

struct ManufacturabilityReport {
    // The surface.
    SurfaceKind kind = SurfaceKind::BSpline;
    Shading shading = Shading::Flat;
    int nx = 0, ny = 0;
    Aperture aperture;
    double pitchXMm = 0, pitchYMm = 0;
    // The part.
    PartSpec part;
    double volumeMm3 = 0;  // exact (part.h)
    // The checks. Curvature radii are +inf where the surface is nowhere concave.
    SurfaceAnalysis analysis;
    double minConcaveRadiusMm = 0;  // the face, seen from its free side (where the tool is)
    double minConcaveXMm = 0, minConcaveYMm = 0;
    std::optional<double> backMinConcaveRadiusMm;  // a shell's back, seen from behind
    double minThicknessLimitMm = 0;
    double maxSlopeLimitDeg = 0;
    std::optional<double> toolRadiusMm;
    double chordToleranceMm = 0;
    std::vector<std::string> checks;     // the JSON keys of the checks this kind gets
    std::optional<CreaseCheck> creases;  // a mesh's
    std::optional<StepCheck> steps;      // a facet grid's (addFacetedPart)
    long long facetsNarrowerThanTool = 0;
    // What was written.
    std::optional<MeshReport> mesh;
    std::optional<BrepSummary> brep;
    ExportOutputs files;
    std::string productName;
    double secondsAnalysis = 0, secondsTotal = 0;
    std::vector<std::string> warnings;
};

// The surface and part checks (everything but the files): concave radii or creases,
// limits, warnings.
ManufacturabilityReport assessPart(const Surface& surface, const SurfaceAnalysis& analysis,
                                   const PartSpec& part, const ExportOptions& options);

// Adds what the faceted part of a facet grid shows (its step walls, saddle reliefs and their
// volume, which the part's volume then excludes) and the inside-corner warning.
void addFacetedPart(ManufacturabilityReport* report, const FacetedPart& part);

// Adds the warnings that depend on the files (mesh deviation, B-rep validity).
void addFileWarnings(ManufacturabilityReport* report);

nlohmann::json toJson(const ManufacturabilityReport& report);
std::string toText(const ManufacturabilityReport& report);

}  // namespace caustic
