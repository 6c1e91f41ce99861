#include "caustic/surface_analysis.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "caustic/base/error.h"

namespace caustic {

namespace {

// Gauss-Legendre nodes and weights on [0, 1] (Newton on the Legendre recurrence).
struct Gauss {
    std::vector<double> t, w;
};

Gauss gaussLegendre(int n) {
    Gauss g;
    for (int i = 1; i <= n; ++i) {
        double x = std::cos(kPi * (i - 0.25) / (n + 0.5)), dp = 0;
        for (int it = 0; it < 100; ++it) {
            double p0 = 1, p1 = x;
            for (int k = 2; k <= n; ++k) {
                const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (x * p1 - p0) / (x * x - 1);
            const double dx = p1 / dp;
            x -= dx;
            if (std::fabs(dx) < 1e-16) break;
        }
        g.t.push_back(0.5 * (1 - x));
        g.w.push_back(1.0 / ((1 - x * x) * dp * dp));  // 2 / ((1-x^2) p'^2), halved for [0,1]
    }
    return g;
}

// Sums f(d, x, y) * dA over the aperture with an n-point rule per span and axis.
template <typename F>
double integrate(const Surface& s, int n, F&& f) {
    const Gauss g = gaussLegendre(n);
    const SurfaceGrid& grid = s.grid();
    double total = 0;
    for (int j = 0; j < grid.spansY(); ++j) {
        for (int i = 0; i < grid.spansX(); ++i) {
            double span = 0;
            for (int b = 0; b < n; ++b)
                for (int a = 0; a < n; ++a) {
                    const double x = grid.x0Mm + (i + g.t[a]) * grid.hxMm;
                    const double y = grid.y0Mm + (j + g.t[b]) * grid.hyMm;
                    span += g.w[a] * g.w[b] * f(s.evaluate(x, y));
                }
            total += span * grid.hxMm * grid.hyMm;
        }
    }
    return total;
}

double meanCurvature2(const HeightDerivatives& d, double w) {
    // 2H = ((1 + zx^2) zyy - 2 zx zy zxy + (1 + zy^2) zxx) / w^3
    return ((1 + d.zx * d.zx) * d.zyy - 2 * d.zx * d.zy * d.zxy + (1 + d.zy * d.zy) * d.zxx) /
           (w * w * w);
}

}  // namespace

PrincipalCurvatures principalCurvatures(const HeightDerivatives& d) {
    // The shape operator S = I^-1 II = [[a, b], [c, d]] / w^3 with the entries below; its
    // eigenvalues are tr/2 +- sqrt((a - d)^2 / 4 + b c). This form (not sqrt(H^2 - K))
    // keeps umbilics (k1 = k2, a paraboloid's vertex) exact instead of losing half the
    // digits to cancellation.
    const double e = 1 + d.zx * d.zx, f = d.zx * d.zy, g = 1 + d.zy * d.zy;
    const double w = std::sqrt(1 + d.zx * d.zx + d.zy * d.zy), w3 = w * w * w;
    const double a = g * d.zxx - f * d.zxy, b = g * d.zxy - f * d.zyy;
    const double c = e * d.zxy - f * d.zxx, dd = e * d.zyy - f * d.zxy;
    const double half = 0.5 * (a + dd) / w3;
    const double r = std::sqrt(std::max(0.25 * (a - dd) * (a - dd) + b * c, 0.0)) / w3;
    return {half - r, half + r};
}

double slopeDeg(const HeightDerivatives& d) {
    return std::atan(std::hypot(d.zx, d.zy)) * 180.0 / kPi;
}

double heightIntegralMm3(const Surface& s) {
    if (s.kind() != SurfaceKind::BSpline) return analysePiecewise(s).heightIntegralMm3;
    // z is a bicubic polynomial on each span: two Gauss points per axis integrate it exactly.
    return integrate(s, 2, [](const HeightDerivatives& d) { return d.z; });
}

double shellVolumeMm3(const Surface& s, double t, int side) {
    CAUSTIC_CHECK(s.kind() == SurfaceKind::BSpline);
    CAUSTIC_CHECK(side == -1 || side == 1);
    return integrate(s, 8, [&](const HeightDerivatives& d) {
        const double w = std::sqrt(1 + d.zx * d.zx + d.zy * d.zy);
        // Curvatures seen from the free side: the upward ones when the material is below.
        const double h2 = -side * meanCurvature2(d, w);
        const double k = (d.zxx * d.zyy - d.zxy * d.zxy) / (w * w * w * w);
        return (t + t * t / 2 * h2 + t * t * t / 3 * k) * w;
    });
}

SurfaceAnalysis analyseSurface(const Surface& s, double tolMm) {
    if (s.kind() != SurfaceKind::BSpline) return analysePiecewise(s);
    const TessellationGrid g = chooseTessellation(s, tolMm, 8);
    SurfaceAnalysis a;
    a.zMin.value = INFINITY;
    a.zMax.value = -INFINITY;
    a.sampleBoundMm = g.boundMm;
    auto keepMax = [](SurfaceExtreme& e, double v, double x, double y) {
        if (v > e.value) e = {v, x, y};
    };
    for (double y : g.ysMm) {
        for (double x : g.xsMm) {
            const HeightDerivatives d = s.evaluate(x, y);
            if (d.z < a.zMin.value) a.zMin = {d.z, x, y};
            keepMax(a.zMax, d.z, x, y);
            keepMax(a.maxSlopeDeg, slopeDeg(d), x, y);
            const PrincipalCurvatures k = principalCurvatures(d);
            keepMax(a.maxCurvatureUp, k.kMax, x, y);
            keepMax(a.maxCurvatureDown, -k.kMin, x, y);
        }
    }
    a.samples = static_cast<std::int64_t>(g.xsMm.size() * g.ysMm.size());
    a.heightIntegralMm3 = heightIntegralMm3(s);
    a.areaMm2 = integrate(
        s, 6, [](const HeightDerivatives& d) { return std::sqrt(1 + d.zx * d.zx + d.zy * d.zy); });
    return a;
}

}  // namespace caustic
