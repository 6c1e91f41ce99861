// Checks that need the scene and its surface together; each failure is an InputError that
// names the scene file and the key at fault.
#pragma once

#include <cstdint>
#include <string>

#include "caustic/render/renderer.h"
#include "caustic/scene/scene.h"
#include "caustic/scene/scene_io.h"  // checkSampleBudget
#include "caustic/scene/surface.h"

namespace caustic {

// Bytes the CPU renderer holds for this scene (chunk buffers and one image).
std::int64_t cpuRendererBytes(const Scene& scene, const SurfaceGrid& grid);

// The closest a point light may come to the surface for `samplesPerPatch` samples per patch
// on `grid`, in mm: kLightDistanceInSpacings sample spacings sqrt(hx hy / N). Closer, the
// light's footprint on the surface (Eq. 4 falls off over a radius of about the distance) is
// narrower than the sampling can resolve: over a flat surface, for the worst of 144 light
// positions, the flux estimate is off by 8% at one spacing and by 0.5% at two (0.08% at
// three); tests/core/extremes_test.cpp checks 1% at the limit. 0 for a directional light.
inline constexpr double kLightDistanceInSpacings = 2.0;
double minimumLightDistanceMm(const Scene& scene, const SurfaceGrid& grid, int samplesPerPatch);

// Distance from a point light to the surface, in mm: to the box of the aperture and the
// control heights when the light is outside it, else to the surface straight below or above.
double lightToSurfaceDistanceMm(const Scene& scene, const Surface& surface);

// - the receiver plane lies clear of the surface (the control heights bound the surface);
// - a slab's bottom face lies below the surface (its control heights);
// - a point light is at least minimumLightDistanceMm from the surface at the scene's samples;
// - the receiver fits in memory;
// - light reaches the receiver: a quick render (16 samples per patch) lands some flux on it.
void checkSceneWithSurface(const Scene& scene, const Surface& surface);

}  // namespace caustic
