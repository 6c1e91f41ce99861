// The benchmark configurations of docs/benchmarks.md, built in code so that they need no files:
//  water:     12 x 12 control points (81 patches), 100 x 100 mm, refractive, 128 x 128 receiver
//  reflector: 64 x 64 control points (3,721 patches), parabolic mirror, 256 x 256 receiver
// Both at 2,048 samples per patch, with a seeded wavy surface so that the caustic is not flat.
#pragma once

#include <cstdint>

#include "caustic/scene/scene.h"
#include "caustic/scene/surface.h"

namespace caustic::bench {

Scene waterScene();
Scene reflectorScene();
// The scene's initial surface plus seeded smooth noise of the given amplitude (mm).
Surface wavySurface(const Scene& scene, double amplitudeMm, std::uint32_t seed);

}  // namespace caustic::bench
