// Checks that need the scene and its surface together; each failure is an InputError that
// names the scene file and the key at fault.
#pragma once

#include <cstdint>
#include <string>

#include "caustic/renderer.h"
#include "caustic/scene.h"
#include "caustic/surface.h"

namespace caustic {

// The most samples one evaluation (one render) may trace: (nx - 3)(ny - 3) patches times the
// samples per patch. 2^32 is a 1024 x 1024 control grid at 4096 samples per patch, minutes
// per render; more is a typo, not a design.
inline constexpr std::int64_t kMaxSamplesPerEvaluation = std::int64_t(1) << 32;

// Raises InputError(file, pointer, ...) naming the limit when `samplesPerPatch` samples on
// each patch of the scene's control grid exceed kMaxSamplesPerEvaluation.
void checkSampleBudget(const Scene& scene, int samplesPerPatch, const std::string& file,
                       const std::string& pointer);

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
