// The paper's geometry error: RMS height difference between two surfaces over the aperture
// at n x n fixed locations (the centres of an n x n grid of cells; the paper used 100 x 100).
#pragma once

#include "caustic/scene/surface.h"

namespace caustic {

struct GeometryError {
    double rmsMm = 0;               // raw
    double rmsOffsetRemovedMm = 0;  // with the mean height difference removed
    double meanOffsetMm = 0;        // mean of (a - b)
    double maxAbsMm = 0;
};

// a and b must share the aperture (their control grids may differ).
GeometryError geometryError(const Surface& a, const Surface& b, int n = 100);

}  // namespace caustic
