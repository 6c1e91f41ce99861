// The peer of the CPU renderer in benchmarks: the same physics written the plain way a first
// implementation would (double arithmetic, one sample at a time, std::thread per half of the
// patches, a private image per thread). It exists only to be timed against; its image is
// checked against the renderer's in the benchmark so that both do the same work.
#pragma once

#include <vector>

#include "caustic/scene/scene.h"

namespace caustic::bench {

void plainRender(const Scene& scene, const SurfaceGrid& grid, const double* heights,
                 int samplesPerPatch, int threads, std::vector<double>* fluxW);

}  // namespace caustic::bench
