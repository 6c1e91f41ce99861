// Surfaces, scenes and folders shared by the CAD export tests. No OpenCASCADE or OpenMesh
// header here: every test translation unit may include it.
#pragma once

#include <filesystem>
#include <string>

#include "caustic/scene_io.h"
#include "caustic/surface.h"

namespace caustic::test {

std::string sourcePath(const std::string& relative);

// samples/water (refractor, 12 x 12, ripple) and samples/reflector (mirror, 12 x 12).
LoadedScene waterScene();
Surface waterSurface();
LoadedScene reflectorScene();
Surface reflectorSurface();

// z = z0 + (x^2 + y^2) / (4 f) over [-a, a]^2 with n x n control points (exact in the spline).
Surface paraboloid(double a, int n, double focalMm, double z0Mm);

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
