#include "caustic/bspline.h"

#include <algorithm>
#include <cmath>

#include "caustic/error.h"

namespace caustic {

BSplineSurface::BSplineSurface(Aperture aperture, int nx, int ny, std::vector<double> heightsMm)
    : aperture_(aperture), heightsMm_(std::move(heightsMm)) {
    CAUSTIC_CHECK_GE(nx, 4);
    CAUSTIC_CHECK_GE(ny, 4);
    CAUSTIC_CHECK(aperture.x1Mm > aperture.x0Mm && aperture.y1Mm > aperture.y0Mm);
    if (heightsMm_.empty()) heightsMm_.assign(std::size_t(nx) * ny, 0.0);
    CAUSTIC_CHECK_EQ(heightsMm_.size(), std::size_t(nx) * ny);
    grid_.nx = nx;
    grid_.ny = ny;
    grid_.x0Mm = aperture.x0Mm;
    grid_.y0Mm = aperture.y0Mm;
    grid_.hxMm = aperture.widthMm() / (nx - 3);
    grid_.hyMm = aperture.heightMm() / (ny - 3);
    updateFrame();
}

double frameCoordinateMm(double centreMm, double extentMm) {
    if (!(extentMm > 0) || !std::isfinite(centreMm)) return 0.0;
    const double q = std::exp2(std::ceil(std::log2(extentMm)));
    return q * std::nearbyint(centreMm / q);
}

void BSplineSurface::updateFrame() {
    double mean = 0;
    for (double h : heightsMm_) mean += h;
    mean /= static_cast<double>(heightsMm_.size());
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

GridRows::GridRows(const BSplineSurface& s, std::vector<double> xsMm)
    : grid_(s.grid()), mx_(xsMm.size()), combined_(std::size_t(grid_.ny) * mx_) {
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

std::vector<double> BSplineSurface::heightsOnGrid(const std::vector<double>& xsMm,
                                                  const std::vector<double>& ysMm) const {
    const GridRows rows(*this, xsMm);
    std::vector<double> z(ysMm.size() * xsMm.size());
    for (std::size_t r = 0; r < ysMm.size(); ++r) rows.row(ysMm[r], z.data() + r * xsMm.size());
    return z;
}

HeightDerivatives BSplineSurface::evaluate(double xMm, double yMm) const {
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

}  // namespace caustic
