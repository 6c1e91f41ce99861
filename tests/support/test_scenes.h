// Scenes built in code for the physics tests.
#pragma once

#include <vector>

#include "caustic/scene/scene.h"
#include "caustic/scene/surface.h"

namespace caustic::test {

// A flat surface z = 0 over [-a, a]^2 with n x n control points, a point light at height h
// above the origin, and a receiver plane at zr covering [-r, r]^2 with res x res pixels.
Scene flatScene(MaterialType material, LightType light, double a, int n, double h, double zr,
                double r, int res);

// The receiver plane through originMm: the z plane rotated by tiltDeg about the x axis
// (normal (0, -sin, cos), u = +x, v = (0, cos, sin)), covering [-r, r]^2 of the plane from
// its origin with res x res pixels.
Receiver tiltedReceiver(Vec3d originMm, double tiltDeg, double r, int res);

// The scene's initial surface plus seeded uniform noise in [-amp, amp] mm on every control
// height, and `lift` mm on all of them.
Surface wavy(const Scene& scene, double amp, unsigned seed, double lift = 0);

// Flux per pixel (W) of the scene's CPU render of `s` with `samples` Hammersley samples per
// patch (seed 0) and the given splat.
std::vector<double> renderFlux(const Scene& scene, const Surface& s, int samples = 1024,
                               SplatKind splat = SplatKind::Bilinear);

// The sum of an image's values (a flux image's total flux in W).
double total(const std::vector<double>& f);

// Relative L2 distance ||a - b|| / ||b||.
double relativeL2(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace caustic::test
