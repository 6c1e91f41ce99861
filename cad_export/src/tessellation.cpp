#include "caustic/tessellation.h"

#include <algorithm>
#include <cmath>

#include "caustic/base/error.h"

namespace caustic {

std::vector<double> hessianBounds(const Surface& s) {
    // The bound comes from the B-spline's control heights.
    CAUSTIC_CHECK(s.kind() == SurfaceKind::BSpline);
    const int nx = s.nx(), ny = s.ny();
    const double hx = s.grid().hxMm, hy = s.grid().hyMm;
    auto c = [&](int i, int j) { return s.heightMm(i, j); };
    std::vector<double> m(std::size_t(nx - 3) * (ny - 3));
    for (int j = 0; j + 3 < ny; ++j) {
        for (int i = 0; i + 3 < nx; ++i) {
            double bxx = 0, byy = 0, bxy = 0;
            for (int b = 0; b < 4; ++b)
                for (int a = 0; a < 2; ++a) {
                    bxx = std::max(bxx, std::fabs(c(i + a, j + b) - 2 * c(i + a + 1, j + b) +
                                                  c(i + a + 2, j + b)));
                    byy = std::max(byy, std::fabs(c(i + b, j + a) - 2 * c(i + b, j + a + 1) +
                                                  c(i + b, j + a + 2)));
                }
            for (int b = 0; b < 3; ++b)
                for (int a = 0; a < 3; ++a)
                    bxy = std::max(bxy, std::fabs(c(i + a + 1, j + b + 1) - c(i + a, j + b + 1) -
                                                  c(i + a + 1, j + b) + c(i + a, j + b)));
            bxx /= hx * hx;
            byy /= hy * hy;
            bxy /= hx * hy;
            // Gershgorin: the spectral norm of a symmetric 2x2 matrix is at most its largest
            // absolute row sum.
            m[std::size_t(j) * (nx - 3) + i] = std::max(bxx + bxy, bxy + byy);
        }
    }
    return m;
}

namespace {

std::vector<double> gridLines(double lo, double hi, const std::vector<int>& steps) {
    const int spans = static_cast<int>(steps.size());
    std::vector<double> xs;
    for (int i = 0; i < spans; ++i)
        for (int k = 0; k < steps[i]; ++k)
            xs.push_back(lo + (hi - lo) * (i + double(k) / steps[i]) / spans);
    xs.push_back(hi);  // exactly the aperture's border
    return xs;
}

double gridBound(const Surface& s, const std::vector<double>& m, const std::vector<int>& stepsX,
                 const std::vector<int>& stepsY) {
    const int sx = s.nx() - 3, sy = s.ny() - 3;
    double bound = 0;
    for (int j = 0; j < sy; ++j)
        for (int i = 0; i < sx; ++i) {
            const double dx = s.grid().hxMm / stepsX[i], dy = s.grid().hyMm / stepsY[j];
            bound = std::max(bound, m[std::size_t(j) * sx + i] * (dx * dx + dy * dy) / 8);
        }
    return bound;
}

}  // namespace

TessellationGrid makeTessellation(const Surface& s, std::vector<int> stepsX,
                                  std::vector<int> stepsY) {
    CAUSTIC_CHECK_EQ(stepsX.size(), std::size_t(s.nx() - 3));
    CAUSTIC_CHECK_EQ(stepsY.size(), std::size_t(s.ny() - 3));
    TessellationGrid g;
    g.stepsX = std::move(stepsX);
    g.stepsY = std::move(stepsY);
    for (int k : g.stepsX) g.columns += k;
    for (int k : g.stepsY) g.rows += k;
    g.boundMm = gridBound(s, hessianBounds(s), g.stepsX, g.stepsY);
    g.xsMm = gridLines(s.aperture().x0Mm, s.aperture().x1Mm, g.stepsX);
    g.ysMm = gridLines(s.aperture().y0Mm, s.aperture().y1Mm, g.stepsY);
    return g;
}

TessellationGrid chooseTessellation(const Surface& s, double tolMm, int minSteps, double stepsScale,
                                    long long maxCells) {
    CAUSTIC_CHECK(tolMm > 0);
    CAUSTIC_CHECK_GE(minSteps, 1);
    CAUSTIC_CHECK(stepsScale >= 1);
    const int sx = s.nx() - 3, sy = s.ny() - 3;
    const std::vector<double> m = hessianBounds(s);
    // dx^2 <= 4 tol / M for the largest M of the span column, dy^2 likewise per row: then
    // M (dx^2 + dy^2) / 8 <= tol on every cell.
    std::vector<double> mx(sx, 0.0), my(sy, 0.0);
    for (int j = 0; j < sy; ++j)
        for (int i = 0; i < sx; ++i) {
            mx[i] = std::max(mx[i], m[std::size_t(j) * sx + i]);
            my[j] = std::max(my[j], m[std::size_t(j) * sx + i]);
        }
    // Steps are capped so that absurd surfaces overflow nothing; the cell count then
    // exceeds any limit and the caller refuses the mesh.
    auto steps = [&](double h, double mSpan) {
        const double need = std::ceil(stepsScale * h * std::sqrt(mSpan / (4 * tolMm)));
        return static_cast<int>(std::clamp(need, double(minSteps), 1e8));
    };
    TessellationGrid g;
    g.stepsX.resize(sx);
    g.stepsY.resize(sy);
    for (int i = 0; i < sx; ++i) g.columns += g.stepsX[i] = steps(s.grid().hxMm, mx[i]);
    for (int j = 0; j < sy; ++j) g.rows += g.stepsY[j] = steps(s.grid().hyMm, my[j]);
    g.boundMm = gridBound(s, m, g.stepsX, g.stepsY);
    if (double(g.columns) * double(g.rows) <= double(maxCells)) {
        g.xsMm = gridLines(s.aperture().x0Mm, s.aperture().x1Mm, g.stepsX);
        g.ysMm = gridLines(s.aperture().y0Mm, s.aperture().y1Mm, g.stepsY);
    }
    return g;
}

}  // namespace caustic
