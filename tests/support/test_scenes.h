// Scenes built in code for the physics tests.
#pragma once

#include "caustic/scene.h"
#include "caustic/surface.h"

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

// Relative L2 distance ||a - b|| / ||b||.
double relativeL2(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace caustic::test
