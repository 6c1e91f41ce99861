#include "caustic/scene/geometry_error.h"

#include <cmath>

#include "caustic/base/error.h"

namespace caustic {

GeometryError geometryError(const Surface& a, const Surface& b, int n) {
    CAUSTIC_CHECK_GE(n, 1);
    const Aperture& ap = a.aperture();
    std::vector<double> xs(n), ys(n);
    for (int i = 0; i < n; ++i) {
        xs[i] = ap.x0Mm + (i + 0.5) * ap.widthMm() / n;
        ys[i] = ap.y0Mm + (i + 0.5) * ap.heightMm() / n;
    }
    const GridRows ra(a, xs), rb(b, xs);
    std::vector<double> za(n), zb(n);
    double sum = 0, sum2 = 0, maxAbs = 0;
    for (int r = 0; r < n; ++r) {
        ra.row(ys[r], za.data());
        rb.row(ys[r], zb.data());
        for (int c = 0; c < n; ++c) {
            const double d = za[c] - zb[c];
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
