#include "caustic/optimize/multires.h"

#include <algorithm>
#include <cmath>

#include "caustic/base/error.h"
#include "caustic/scene/sampling.h"

namespace caustic {

MultiresParametrization::MultiresParametrization(int nx, int ny, std::vector<MultiresLevel> levels,
                                                 std::vector<double> fineScale)
    : nx_(nx),
      ny_(ny),
      levels_(std::move(levels)),
      fineScale_(std::move(fineScale)),
      dimension_(nx * ny) {
    CAUSTIC_CHECK(fineScale_.empty() || static_cast<int>(fineScale_.size()) == nx * ny);
    for (const MultiresLevel& l : levels_) {
        CAUSTIC_CHECK_GE(l.grid, 2);
        dimension_ += l.grid * l.grid;
    }
}

void MultiresParametrization::apply(const double* theta0, const double* u, double* theta) const {
    const int p = nx_ * ny_;
    if (fineScale_.empty())
        for (int i = 0; i < p; ++i) theta[i] = theta0[i] + u[i];
    else
        for (int i = 0; i < p; ++i) theta[i] = theta0[i] + fineScale_[i] * u[i];
    const double* ul = u + p;
    for (const MultiresLevel& l : levels_) {
        const int m = l.grid;
        for (int j = 0; j < ny_; ++j) {
            // Control point (i, j) sits at coarse coordinates scaled to [0, m-1].
            const double gy = ny_ > 1 ? double(j) * (m - 1) / (ny_ - 1) : 0.0;
            const int j0 = std::min(m - 2, static_cast<int>(gy));
            const double ty = gy - j0;
            for (int i = 0; i < nx_; ++i) {
                const double gx = nx_ > 1 ? double(i) * (m - 1) / (nx_ - 1) : 0.0;
                const int i0 = std::min(m - 2, static_cast<int>(gx));
                const double tx = gx - i0;
                const double v =
                    (1 - tx) * (1 - ty) * ul[j0 * m + i0] + tx * (1 - ty) * ul[j0 * m + i0 + 1] +
                    (1 - tx) * ty * ul[(j0 + 1) * m + i0] + tx * ty * ul[(j0 + 1) * m + i0 + 1];
                theta[j * nx_ + i] += l.weight * v;
            }
        }
        ul += m * m;
    }
}

std::vector<double> Parametrization::apply(const std::vector<double>& theta0,
                                           const std::vector<double>& u) const {
    CAUSTIC_CHECK_EQ(static_cast<int>(theta0.size()), fineCount());
    CAUSTIC_CHECK_EQ(static_cast<int>(u.size()), dimension());
    std::vector<double> theta(theta0.size());
    apply(theta0.data(), u.data(), theta.data());
    return theta;
}

double Parametrization::typicalGain(int samples) const {
    const std::vector<double> zero(fineCount(), 0.0);
    std::vector<double> d(dimension()), theta(fineCount());
    double total = 0;
    for (int s = 0; s < samples; ++s) {
        for (int i = 0; i < dimension(); ++i)
            d[i] = (hash32(0x51ED27u * (s + 1) + 7919u * i) & 1u) ? 1.0 : -1.0;
        apply(zero.data(), d.data(), theta.data());
        for (double& t : theta) t = std::fabs(t);
        std::nth_element(theta.begin(), theta.begin() + fineCount() / 2, theta.end());
        total += theta[fineCount() / 2];
    }
    return total / samples;
}

std::vector<double> meanHeightWeights(int nx, int ny) {
    auto axis = [](int n) {
        const double integral[4] = {1.0 / 24, 11.0 / 24, 11.0 / 24, 1.0 / 24};
        std::vector<double> w(n, 0.0);
        for (int span = 0; span < n - 3; ++span)
            for (int a = 0; a < 4; ++a) w[span + a] += integral[a] / (n - 3);
        return w;
    };
    const std::vector<double> a = axis(nx), b = axis(ny);
    std::vector<double> w(std::size_t(nx) * ny);
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) w[std::size_t(j) * nx + i] = a[i] * b[j];
    return w;
}

std::vector<double> meanHeightWeights(const SurfaceGrid& g) {
    const int nx = g.nx, ny = g.ny;
    if (g.kind == SurfaceKind::BSpline) return meanHeightWeights(nx, ny);
    if (g.kind == SurfaceKind::Facets) return {};
    // A mesh quad's mean is (h00 + 2 h10 + 2 h01 + h11) / 6: its two triangles' vertex means.
    std::vector<double> w(std::size_t(nx) * ny, 0.0);
    const double quads = double(nx - 1) * (ny - 1);
    for (int j = 0; j + 1 < ny; ++j) {
        for (int i = 0; i + 1 < nx; ++i) {
            const std::size_t k = std::size_t(j) * nx + i;
            w[k] += 1.0 / (6 * quads);
            w[k + 1] += 2.0 / (6 * quads);
            w[k + nx] += 2.0 / (6 * quads);
            w[k + nx + 1] += 1.0 / (6 * quads);
        }
    }
    return w;
}

MeanPreservingParametrization::MeanPreservingParametrization(const SurfaceGrid& g,
                                                             std::unique_ptr<Parametrization> inner)
    : w_(meanHeightWeights(g)), inner_(std::move(inner)) {
    CAUSTIC_CHECK(!w_.empty());
    CAUSTIC_CHECK(!inner_ || inner_->fineCount() == static_cast<int>(w_.size()));
}

void MeanPreservingParametrization::apply(const double* theta0, const double* u,
                                          double* theta) const {
    const int p = fineCount();
    scratch_.assign(p, 0.0);
    if (inner_) {
        const std::vector<double> zero(p, 0.0);
        inner_->apply(zero.data(), u, scratch_.data());
    } else {
        std::copy(u, u + p, scratch_.begin());
    }
    double mean = 0;
    for (int i = 0; i < p; ++i) mean += w_[i] * scratch_[i];
    for (int i = 0; i < p; ++i) theta[i] = theta0[i] + scratch_[i] - mean;
}

std::vector<double> diagonalScales(BatchFunction& f, const std::vector<double>& theta, double hMm,
                                   double maxScale) {
    const int p = static_cast<int>(theta.size());
    std::vector<double> batch(std::size_t(2 * p + 1) * p), y(2 * p + 1);
    for (int i = 0; i < p; ++i) {
        std::copy(theta.begin(), theta.end(), batch.begin() + std::size_t(2 * i) * p);
        std::copy(theta.begin(), theta.end(), batch.begin() + std::size_t(2 * i + 1) * p);
        batch[std::size_t(2 * i) * p + i] += hMm;
        batch[std::size_t(2 * i + 1) * p + i] -= hMm;
    }
    std::copy(theta.begin(), theta.end(), batch.begin() + std::size_t(2 * p) * p);
    f.evaluate(batch.data(), 2 * p + 1, y.data());
    std::vector<double> d(p);
    for (int i = 0; i < p; ++i) d[i] = std::max(0.0, y[2 * i] + y[2 * i + 1] - 2 * y[2 * p]);
    std::vector<double> sorted = d;
    std::nth_element(sorted.begin(), sorted.begin() + p / 2, sorted.end());
    const double median = sorted[p / 2];
    std::vector<double> s(p, 1.0);
    if (!(median > 0)) return s;
    for (int i = 0; i < p; ++i)
        s[i] = d[i] > 0 ? std::clamp(std::sqrt(median / d[i]), 1.0 / maxScale, maxScale) : maxScale;
    return s;
}

void ReparametrizedFunction::evaluateBatch(const double* u, int batch, double* out) {
    const int p = p_.fineCount(), d = p_.dimension();
    scratch_.resize(std::size_t(batch) * p);
    for (int b = 0; b < batch; ++b)
        p_.apply(theta0_.data(), u + std::size_t(b) * d, scratch_.data() + std::size_t(b) * p);
    f_.evaluate(scratch_.data(), batch, out);
}

}  // namespace caustic
