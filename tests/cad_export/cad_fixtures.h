// Surfaces, scenes and folders shared by the CAD export tests. No OpenCASCADE or OpenMesh
// header here: every test translation unit may include it.
#pragma once

#include <filesystem>
#include <string>

#include "caustic/scene/scene_io.h"
#include "caustic/scene/surface.h"

namespace caustic::test {

std::string sourcePath(const std::string& relative);

// samples/water (refractor, 12 x 12, ripple) and samples/reflector (mirror, 12 x 12).
LoadedScene waterScene();
Surface waterSurface();
LoadedScene reflectorScene();
Surface reflectorSurface();

// z = z0 + (x^2 + y^2) / (4 f) over [-a, a]^2 with n x n control points (exact in the spline).
Surface paraboloid(double a, int n, double focalMm, double z0Mm);

// A mesh of 9 x 7 vertices over [-20, 25] x [-15, 15] mm: a tilt plus seeded noise of
// +-0.4 mm on every vertex.
Surface noisyMesh();
// A grid of 6 x 5 facets over [-15, 15] x [-10, 15] mm with seeded random heights (+-1 mm)
// and rises (+-1.5 mm): steps that change sign along edges, and saddle corners.
Surface randomFacets();
// `base` with its surface section describing `s` (kind, shading, grid, aperture).
Scene sceneFor(const Surface& s, Scene base);
// The analytic volume of a mesh's or a facet grid's part with a flat back at z = backZMm,
// the material below the face (side -1) or above (+1): for a mesh the prisms of its
// triangles down (or up) to the back, for facets h_f times the facet's area, summed.
double analyticVolume(const Surface& s, double backZMm, int side);

// A fresh, empty folder under the system's temporary folder, named after the running test.
std::filesystem::path freshDir();

// Runs a shell command; returns its exit code and what it printed.
struct Run {
    int code;
    std::string out, err;
};
Run runCommand(const std::string& command, const std::filesystem::path& dir);

std::string slurp(const std::filesystem::path& p);

}  // namespace caustic::test
