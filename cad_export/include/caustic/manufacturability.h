// The manufacturability report of an export: what the part is, whether a 3-axis ball-end
// mill can make it, and how closely the files follow the exact surface. Printed by
// `caustic export` and written as JSON (docs/cad-export.md lists every field).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "caustic/brep_export.h"
#include "caustic/export_options.h"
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

struct ManufacturabilityReport {
    // The surface.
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
    // What was written.
    std::optional<MeshReport> mesh;
    std::optional<BrepSummary> brep;
    ExportOutputs files;
    std::string productName;
    double secondsAnalysis = 0, secondsTotal = 0;
    std::vector<std::string> warnings;
};

// The surface and part checks (everything but the files): concave radii, limits, warnings.
ManufacturabilityReport assessPart(const Surface& surface, const SurfaceAnalysis& analysis,
                                   const PartSpec& part, const ExportOptions& options);

// Adds the warnings that depend on the files (mesh deviation, B-rep validity).
void addFileWarnings(ManufacturabilityReport* report);

nlohmann::json toJson(const ManufacturabilityReport& report);
std::string toText(const ManufacturabilityReport& report);

}  // namespace caustic
