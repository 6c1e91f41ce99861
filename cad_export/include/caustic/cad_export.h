// CAD export of a designed surface: the exact B-spline in STEP and IGES (or, for a mesh or a
// facet grid, the faceted B-rep of its planar pieces), watertight meshes, a part that can be
// made, and its manufacturability report. The one entry point that
// `caustic export`, `caustic design`, the Python module and the FreeCAD workbench share.
#pragma once

#include <string>

#include "caustic/export_options.h"
#include "caustic/manufacturability.h"
#include "caustic/scene/scene.h"
#include "caustic/scene/surface.h"

namespace caustic {

// Heights beyond a kilometre are no part anyone mills (and would overflow the curvature
// arithmetic long before they stopped being finite).
inline constexpr double kMaxExportHeightMm = 1e6;

// Raises InputError (naming `file` and "/heights/k", or a facet grid's "/rise_x/k" and
// "/rise_y/k") unless every parameter is finite and within +-kMaxExportHeightMm.
void checkExportableSurface(const Surface& surface, const std::string& file);

// Checks everything first (the surface fits the scene and is finite, the options are in
// range, the thickness does not cut through the surface, the mesh is not too fine, every
// output path can be written, no path is given twice) and raises InputError before any
// file is touched. Then writes options.outputs, each atomically, and returns the report
// (also written as JSON to options.outputs.report when set).
ManufacturabilityReport exportSurface(const Surface& surface, const Scene& scene,
                                      const ExportOptions& options);

}  // namespace caustic
