#include "caustic/geometry_error.h"

#include <cmath>

#include "caustic/error.h"

namespace caustic {

GeometryError geometryError(const BSplineSurface& a, const BSplineSurface& b, int n) {
    CAUSTIC_CHECK_GE(n, 1);
    const Aperture& ap = a.aperture();
    double sum = 0, sum2 = 0, maxAbs = 0;
    for (int j = 0; j < n; ++j) {
        const double y = ap.y0Mm + (j + 0.5) * ap.heightMm() / n;
        for (int i = 0; i < n; ++i) {
            const double x = ap.x0Mm + (i + 0.5) * ap.widthMm() / n;
            const double d = a.heightAt(x, y) - b.heightAt(x, y);
            sum += d;
            sum2 += d * d;
            maxAbs = std::max(maxAbs, std::fabs(d));
        }
    }
    const double m = double(n) * n;
    GeometryError e;
    e.meanOffsetMm = sum / m;
    e.rmsMm = std::sqrt(sum2 / m);
    e.rmsOffsetRemovedMm = std::sqrt(std::max(0.0, sum2 / m - e.meanOffsetMm * e.meanOffsetMm));
    e.maxAbsMm = maxAbs;
    return e;
}

}  // namespace caustic
