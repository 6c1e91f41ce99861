#include "caustic/scene/surface.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "caustic/base/error.h"

namespace caustic {

Surface::Surface(Aperture aperture, int nx, int ny, std::vector<double> heightsMm)
    : Surface(SurfaceKind::BSpline, Shading::Flat, aperture, nx, ny, std::move(heightsMm)) {}

Surface::Surface(SurfaceKind kind, Shading shading, Aperture aperture, int nx, int ny,
                 std::vector<double> paramsMm)
    : aperture_(aperture), heightsMm_(std::move(paramsMm)) {
    CAUSTIC_CHECK_GE(nx, minimumGridPoints(kind));
    CAUSTIC_CHECK_GE(ny, minimumGridPoints(kind));
    CAUSTIC_CHECK(aperture.x1Mm > aperture.x0Mm && aperture.y1Mm > aperture.y0Mm);
    grid_.kind = kind;
    grid_.shading = kind == SurfaceKind::Mesh ? shading : Shading::Flat;
    grid_.nx = nx;
    grid_.ny = ny;
    const std::size_t n = static_cast<std::size_t>(grid_.parameterCount());
    if (heightsMm_.empty()) heightsMm_.assign(n, 0.0);
    CAUSTIC_CHECK_EQ(heightsMm_.size(), n);
    grid_.x0Mm = aperture.x0Mm;
    grid_.y0Mm = aperture.y0Mm;
    grid_.hxMm = aperture.widthMm() / grid_.spansX();
    grid_.hyMm = aperture.heightMm() / grid_.spansY();
    updateFrame();
}

int minimumGridPoints(SurfaceKind kind) {
    return kind == SurfaceKind::BSpline ? 4 : kind == SurfaceKind::Mesh ? 2 : 1;
}

const char* surfaceKindName(SurfaceKind kind) {
    return kind == SurfaceKind::BSpline ? "bspline" : kind == SurfaceKind::Mesh ? "mesh" : "facets";
}

const char* gridKeyName(SurfaceKind kind) {
    return kind == SurfaceKind::BSpline ? "control_points"
           : kind == SurfaceKind::Mesh  ? "vertices"
                                        : "facets";
}

std::string gridDescription(const SurfaceGrid& g) {
    const std::string size = std::to_string(g.nx) + " x " + std::to_string(g.ny);
    if (g.kind == SurfaceKind::BSpline) return "B-spline " + size + " control points";
    if (g.kind == SurfaceKind::Mesh)
        return std::string(shadingName(g.shading)) + "-shaded mesh " + size + " vertices";
    return size + " facets";
}

const char* shadingName(Shading shading) {
    return shading == Shading::Smooth ? "smooth" : "flat";
}

void expandWindows(const SurfaceGrid& g, const double* params, double* window) {
    const int nx = g.nx, ny = g.ny;
    if (g.kind == SurfaceKind::BSpline) {
        std::copy(params, params + std::size_t(nx) * ny, window);
        return;
    }
    const int wx = g.windowNx();
    if (g.kind == SurfaceKind::Mesh) {
        // The vertices, then the ghost columns of the real rows, then the ghost rows: each ghost
        // continues the border linearly, so that a central difference there is one-sided.
        auto w = [&](int a, int b) -> double& { return window[std::size_t(b) * wx + a]; };
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) w(i + 1, j + 1) = params[std::size_t(j) * nx + i];
        for (int b = 1; b <= ny; ++b) {
            w(0, b) = 2 * w(1, b) - w(2, b);
            w(nx + 1, b) = 2 * w(nx, b) - w(nx - 1, b);
        }
        for (int a = 0; a < wx; ++a) {
            w(a, 0) = 2 * w(a, 1) - w(a, 2);
            w(a, ny + 1) = 2 * w(a, ny) - w(a, ny - 1);
        }
        return;
    }
    // Facets: the control heights of the B-spline span equal to each facet's plane, h + rx (a -
    // 3/2) + ry (b - 3/2) at the span's Greville abscissae a - 1 (a = 0..3).
    const std::size_t n = std::size_t(nx) * ny;
    for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
            const std::size_t f = std::size_t(j) * nx + i;
            const double h = params[f], rx = params[n + f], ry = params[2 * n + f];
            double* w = window + g.windowStart(i, j);
            for (int b = 0; b < 4; ++b)
                for (int a = 0; a < 4; ++a)
                    w[std::size_t(b) * wx + a] = h + rx * (a - 1.5) + ry * (b - 1.5);
        }
    }
}

void foldWindows(const SurfaceGrid& g, const double* window, double* params) {
    const int nx = g.nx, ny = g.ny;
    if (g.kind == SurfaceKind::BSpline) {
        std::copy(window, window + std::size_t(nx) * ny, params);
        return;
    }
    const int wx = g.windowNx();
    if (g.kind == SurfaceKind::Mesh) {
        // expandWindows' steps transposed, in reverse order.
        std::vector<double> t(window, window + g.windowCount());
        auto w = [&](int a, int b) -> double& { return t[std::size_t(b) * wx + a]; };
        for (int a = 0; a < wx; ++a) {
            w(a, ny) += 2 * w(a, ny + 1);
            w(a, ny - 1) -= w(a, ny + 1);
            w(a, 1) += 2 * w(a, 0);
            w(a, 2) -= w(a, 0);
        }
        for (int b = 1; b <= ny; ++b) {
            w(nx, b) += 2 * w(nx + 1, b);
            w(nx - 1, b) -= w(nx + 1, b);
            w(1, b) += 2 * w(0, b);
            w(2, b) -= w(0, b);
        }
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) params[std::size_t(j) * nx + i] = w(i + 1, j + 1);
        return;
    }
    const std::size_t n = std::size_t(nx) * ny;
    for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
            const std::size_t f = std::size_t(j) * nx + i;
            const double* w = window + g.windowStart(i, j);
            double h = 0, rx = 0, ry = 0;
            for (int b = 0; b < 4; ++b) {
                for (int a = 0; a < 4; ++a) {
                    const double v = w[std::size_t(b) * wx + a];
                    h += v;
                    rx += v * (a - 1.5);
                    ry += v * (b - 1.5);
                }
            }
            params[f] = h;
            params[n + f] = rx;
            params[2 * n + f] = ry;
        }
    }
}

double frameCoordinateMm(double centreMm, double extentMm) {
    if (!(extentMm > 0) || !std::isfinite(centreMm)) return 0.0;
    const double q = std::exp2(std::ceil(std::log2(extentMm)));
    return q * std::nearbyint(centreMm / q);
}

void Surface::updateFrame() {
    // The heights only: a facet grid's rises are differences.
    const std::size_t n = std::size_t(grid_.nx) * grid_.ny;
    double mean = 0;
    for (std::size_t k = 0; k < n; ++k) mean += heightsMm_[k];
    mean /= static_cast<double>(n);
    grid_.zFrameMm = frameCoordinateMm(mean, std::max(aperture_.widthMm(), aperture_.heightMm()));
}

namespace {

// The span and basis weights of one coordinate (in spans from the grid's origin), as evaluate.
void spanWeights(double s, int count, int& first, double w[4]) {
    first = std::clamp(static_cast<int>(std::floor(s)), 0, count - 4);
    double dw[4];
    cubicBasis(s - first, w, dw);
}

}  // namespace

GridRows::GridRows(const Surface& s, std::vector<double> xsMm)
    : grid_(s.grid()), mx_(xsMm.size()), combined_(std::size_t(grid_.ny) * mx_) {
    CAUSTIC_CHECK(grid_.kind == SurfaceKind::BSpline);
    const int nx = grid_.nx;
    for (std::size_t c = 0; c < mx_; ++c) {
        int i;
        double bu[4];
        spanWeights((xsMm[c] - grid_.x0Mm) / grid_.hxMm, nx, i, bu);
        for (int j = 0; j < grid_.ny; ++j) {
            const double* h = s.heightsMm().data() + std::size_t(j) * nx + i;
            combined_[std::size_t(j) * mx_ + c] =
                bu[0] * h[0] + bu[1] * h[1] + bu[2] * h[2] + bu[3] * h[3];
        }
    }
}

void GridRows::row(double yMm, double* out) const {
    int j;
    double bv[4];
    spanWeights((yMm - grid_.y0Mm) / grid_.hyMm, grid_.ny, j, bv);
    const double* r = combined_.data() + std::size_t(j) * mx_;
    for (std::size_t c = 0; c < mx_; ++c)
        out[c] =
            bv[0] * r[c] + bv[1] * r[c + mx_] + bv[2] * r[c + 2 * mx_] + bv[3] * r[c + 3 * mx_];
}

std::vector<double> Surface::heightsOnGrid(const std::vector<double>& xsMm,
                                           const std::vector<double>& ysMm) const {
    std::vector<double> z(ysMm.size() * xsMm.size());
    if (grid_.kind != SurfaceKind::BSpline) {
        for (std::size_t r = 0; r < ysMm.size(); ++r)
            for (std::size_t c = 0; c < xsMm.size(); ++c)
                z[r * xsMm.size() + c] = evaluate(xsMm[c], ysMm[r]).z;
        return z;
    }
    const GridRows rows(*this, xsMm);
    for (std::size_t r = 0; r < ysMm.size(); ++r) rows.row(ysMm[r], z.data() + r * xsMm.size());
    return z;
}

HeightDerivatives Surface::evaluate(double xMm, double yMm) const {
    if (grid_.kind != SurfaceKind::BSpline) return evaluatePiecewise(xMm, yMm);
    const double sx = (xMm - grid_.x0Mm) / grid_.hxMm;
    const double sy = (yMm - grid_.y0Mm) / grid_.hyMm;
    const int i = std::clamp(static_cast<int>(std::floor(sx)), 0, grid_.nx - 4);
    const int j = std::clamp(static_cast<int>(std::floor(sy)), 0, grid_.ny - 4);
    const double u = sx - i, v = sy - j;
    double bu[4], dbu[4], d2bu[4], bv[4], dbv[4], d2bv[4];
    cubicBasis(u, bu, dbu);
    cubicBasisSecond(u, d2bu);
    cubicBasis(v, bv, dbv);
    cubicBasisSecond(v, d2bv);
    HeightDerivatives d{0, 0, 0, 0, 0, 0};
    for (int b = 0; b < 4; ++b) {
        for (int a = 0; a < 4; ++a) {
            const double c = heightsMm_[std::size_t(j + b) * grid_.nx + (i + a)];
            d.z += bu[a] * bv[b] * c;
            d.zx += dbu[a] * bv[b] * c;
            d.zy += bu[a] * dbv[b] * c;
            d.zxx += d2bu[a] * bv[b] * c;
            d.zxy += dbu[a] * dbv[b] * c;
            d.zyy += bu[a] * d2bv[b] * c;
        }
    }
    const double hx = grid_.hxMm, hy = grid_.hyMm;
    d.zx /= hx;
    d.zy /= hy;
    d.zxx /= hx * hx;
    d.zxy /= hx * hy;
    d.zyy /= hy * hy;
    return d;
}

HeightDerivatives Surface::evaluatePiecewise(double xMm, double yMm) const {
    const double sx = (xMm - grid_.x0Mm) / grid_.hxMm;
    const double sy = (yMm - grid_.y0Mm) / grid_.hyMm;
    const int i = std::clamp(static_cast<int>(std::floor(sx)), 0, grid_.spansX() - 1);
    const int j = std::clamp(static_cast<int>(std::floor(sy)), 0, grid_.spansY() - 1);
    const double u = sx - i, v = sy - j;
    const int nx = grid_.nx;
    double z, zu, zv;
    if (grid_.kind == SurfaceKind::Facets) {
        const std::size_t n = std::size_t(nx) * grid_.ny, f = std::size_t(j) * nx + i;
        zu = heightsMm_[n + f];
        zv = heightsMm_[2 * n + f];
        z = heightsMm_[f] + zu * (u - 0.5) + zv * (v - 0.5);
    } else {
        // The triangle's plane (mesh_patch.h): the geometry, whatever the shading.
        const double h00 = heightMm(i, j), h10 = heightMm(i + 1, j);
        const double h01 = heightMm(i, j + 1), h11 = heightMm(i + 1, j + 1);
        if (u + v <= 1) {
            zu = h10 - h00;
            zv = h01 - h00;
            z = h00 + zu * u + zv * v;
        } else {
            zu = h11 - h01;
            zv = h11 - h10;
            z = h11 + zu * (u - 1) + zv * (v - 1);
        }
    }
    return {z, zu / grid_.hxMm, zv / grid_.hyMm, 0, 0, 0};
}

}  // namespace caustic
