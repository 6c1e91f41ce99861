// Checks that need the scene and its surface together; each failure is an InputError that
// names the scene file and the key at fault.
#pragma once

#include <cstdint>

#include "caustic/bspline.h"
#include "caustic/renderer.h"
#include "caustic/scene.h"

namespace caustic {

// Bytes the CPU renderer holds for this scene (chunk buffers and one image).
std::int64_t cpuRendererBytes(const Scene& scene, const BSplineGrid& grid);

// - the receiver plane lies clear of the surface (the control heights bound the surface);
// - the receiver fits in memory;
// - light reaches the receiver: a quick render (16 samples per patch) lands some flux on it.
void checkSceneWithSurface(const Scene& scene, const BSplineSurface& surface);

}  // namespace caustic
