#include "caustic/optimize/subspace.h"

#include <algorithm>
#include <cmath>

#include "caustic/base/error.h"
#include "caustic/scene/surface.h"

namespace caustic {

std::vector<double> CoarseSubspace::quasiInterpolant1d(int n, int m) {
    CAUSTIC_CHECK_GE(n, 4);
    CAUSTIC_CHECK_GE(m, 4);
    // Unit aperture [0, 1]: fine pitch hf, coarse pitch hc; fine control i at (i - 1) hf.
    const double hf = 1.0 / (n - 3), hc = 1.0 / (m - 3);
    const double w[3] = {-1.0 / 6.0, 8.0 / 6.0, -1.0 / 6.0};
    std::vector<double> q(std::size_t(n) * m, 0.0);
    for (int i = 0; i < n; ++i) {
        for (int a = -1; a <= 1; ++a) {
            const double x = (i - 1 + a) * hf;
            // The coarse span holding x, the border spans continued beyond the aperture.
            const int s = std::clamp(static_cast<int>(std::floor(x / hc)), 0, m - 4);
            const double t = x / hc - s;
            double b[4], db[4];
            cubicBasis(t, b, db);
            for (int k = 0; k < 4; ++k) q[std::size_t(i) * m + s + k] += w[a + 1] * b[k];
        }
    }
    return q;
}

CoarseSubspace::Band CoarseSubspace::bandOf(const std::vector<double>& q, int n, int m) {
    Band b{std::vector<int>(n, 0), std::vector<int>(n, -1), std::vector<int>(m, 0),
           std::vector<int>(m, -1)};
    for (int i = 0; i < n; ++i)
        for (int a = 0; a < m; ++a) {
            if (q[std::size_t(i) * m + a] == 0.0) continue;
            if (b.rowHi[i] < 0) b.rowLo[i] = a;
            b.rowHi[i] = a;
            if (b.colHi[a] < 0) b.colLo[a] = i;
            b.colHi[a] = i;
        }
    return b;
}

CoarseSubspace::CoarseSubspace(int nx, int ny, int mx, int my)
    : nx_(nx),
      ny_(ny),
      mx_(mx),
      my_(my),
      qx_(quasiInterpolant1d(nx, mx)),
      qy_(quasiInterpolant1d(ny, my)),
      bx_(bandOf(qx_, nx, mx)),
      by_(bandOf(qy_, ny, my)) {}

void CoarseSubspace::apply(const double* u, double* dh) const {
    // T = U Qx^T (my x nx), then dh = Qy T (ny x nx). Each sum runs over the band of its
    // row or column only (a few entries): the products it leaves out are zeros, so the sums
    // are those of the full products, in the same order.
    scratch_.assign(std::size_t(my_) * nx_, 0.0);
    for (int b = 0; b < my_; ++b)
        for (int i = 0; i < nx_; ++i) {
            double acc = 0;
            for (int a = bx_.rowLo[i]; a <= bx_.rowHi[i]; ++a)
                acc += u[b * mx_ + a] * qx_[std::size_t(i) * mx_ + a];
            scratch_[std::size_t(b) * nx_ + i] = acc;
        }
    for (int j = 0; j < ny_; ++j) {
        double* row = dh + std::size_t(j) * nx_;
        for (int i = 0; i < nx_; ++i) row[i] = 0;
        for (int b = by_.rowLo[j]; b <= by_.rowHi[j]; ++b) {
            const double q = qy_[std::size_t(j) * my_ + b];
            const double* t = scratch_.data() + std::size_t(b) * nx_;
            for (int i = 0; i < nx_; ++i) row[i] += q * t[i];
        }
    }
}

void CoarseSubspace::applyTranspose(const double* g, double* gu) const {
    // T = Qy^T G (my x nx), then gu = T Qx (my x mx).
    scratch_.assign(std::size_t(my_) * nx_, 0.0);
    for (int j = 0; j < ny_; ++j)
        for (int b = by_.rowLo[j]; b <= by_.rowHi[j]; ++b) {
            const double q = qy_[std::size_t(j) * my_ + b];
            if (q == 0.0) continue;
            for (int i = 0; i < nx_; ++i)
                scratch_[std::size_t(b) * nx_ + i] += q * g[std::size_t(j) * nx_ + i];
        }
    for (int b = 0; b < my_; ++b)
        for (int a = 0; a < mx_; ++a) {
            double acc = 0;
            for (int i = bx_.colLo[a]; i <= bx_.colHi[a]; ++i)
                acc += scratch_[std::size_t(b) * nx_ + i] * qx_[std::size_t(i) * mx_ + a];
            gu[b * mx_ + a] = acc;
        }
}

}  // namespace caustic
