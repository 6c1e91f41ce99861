#include "caustic/optimize/least_squares.h"

#include <algorithm>
#include <cstring>

#include "caustic/base/error.h"
#include "caustic/base/scope_seconds.h"

namespace caustic {

double LeastSquaresProblem::valueAndGradient(const double* u, double* gradient) {
    std::vector<double> r(residualCount());
    const double f = residual(u, r.data());
    jacobianTransposeVector(u, r.data(), gradient);
    const double s = 2.0 / static_cast<double>(residualCount());
    for (int i = 0; i < dimension(); ++i) gradient[i] *= s;
    return f;
}

void LeastSquaresProblem::normalProduct(const double* u, const double* v, double* out) {
    std::vector<double> jv(residualCount());
    jacobianVector(u, v, jv.data());
    jacobianTransposeVector(u, jv.data(), out);
}

FitProblem::FitProblem(ImageFit& fit, std::vector<double> h0,
                       std::shared_ptr<const CoarseSubspace> subspace,
                       std::vector<double> meanWeights)
    : fit_(fit),
      h0_(std::move(h0)),
      subspace_(std::move(subspace)),
      meanWeights_(std::move(meanWeights)) {
    CAUSTIC_CHECK_EQ(static_cast<int>(h0_.size()), fit_.dimension());
    if (subspace_) CAUSTIC_CHECK_EQ(subspace_->fineCount(), fit_.dimension());
    CAUSTIC_CHECK(meanWeights_.empty() || meanWeights_.size() == h0_.size());
}

void FitProblem::keepMean(double* d) const {
    if (meanWeights_.empty()) return;
    double m = 0;
    for (std::size_t i = 0; i < h0_.size(); ++i) m += meanWeights_[i] * d[i];
    for (std::size_t i = 0; i < h0_.size(); ++i) d[i] -= m;
}

void FitProblem::keepMeanTranspose(double* g) const {
    if (meanWeights_.empty()) return;
    double s = 0;
    for (std::size_t i = 0; i < h0_.size(); ++i) s += g[i];
    for (std::size_t i = 0; i < h0_.size(); ++i) g[i] -= s * meanWeights_[i];
}

int FitProblem::dimension() const {
    return subspace_ ? subspace_->coarseCount() : fit_.dimension();
}

std::vector<double> FitProblem::heights(const double* u) const {
    ScopeSeconds t(subspaceSeconds_);
    std::vector<double> h(h0_.size());
    if (subspace_)
        subspace_->apply(u, h.data());
    else
        std::copy(u, u + h.size(), h.begin());
    keepMean(h.data());
    for (std::size_t i = 0; i < h.size(); ++i) h[i] += h0_[i];
    return h;
}

const std::vector<double>& FitProblem::heightsAt(const double* u) {
    const std::size_t d = static_cast<std::size_t>(dimension());
    if (lastU_.size() != d || std::memcmp(lastU_.data(), u, d * sizeof(double)) != 0) {
        lastHeights_ = heights(u);
        lastU_.assign(u, u + d);
    }
    return lastHeights_;
}

double FitProblem::residual(const double* u, double* r) {
    const std::vector<double> h = heights(u);
    return fit_.value(h.data(), r);
}

void FitProblem::values(const double* u, int batch, double* f) {
    const std::size_t p = h0_.size(), d = static_cast<std::size_t>(dimension());
    std::vector<double> h(batch * p);
    for (int b = 0; b < batch; ++b) {
        const std::vector<double> hb = heights(u + b * d);
        std::copy(hb.begin(), hb.end(), h.begin() + b * p);
    }
    fit_.values(h.data(), batch, f);
}

void FitProblem::directionOnHeights(const double* v) {
    ScopeSeconds t(subspaceSeconds_);
    scratch_.resize(h0_.size());
    if (subspace_)
        subspace_->apply(v, scratch_.data());
    else
        std::copy(v, v + h0_.size(), scratch_.begin());
    keepMean(scratch_.data());
}

void FitProblem::backToCoordinates(double* onHeights, double* out) const {
    ScopeSeconds t(subspaceSeconds_);
    keepMeanTranspose(onHeights);
    if (subspace_)
        subspace_->applyTranspose(onHeights, out);
    else
        std::copy(onHeights, onHeights + h0_.size(), out);
}

void FitProblem::jacobianVector(const double* u, const double* v, double* out) {
    const std::vector<double>& h = heightsAt(u);
    directionOnHeights(v);
    fit_.residualJacobianVector(h.data(), scratch_.data(), out);
}

void FitProblem::jacobianTransposeVector(const double* u, const double* w, double* out) {
    const std::vector<double>& h = heightsAt(u);
    scratch_.resize(h0_.size());
    fit_.residualJacobianTransposeVector(h.data(), w, scratch_.data());
    backToCoordinates(scratch_.data(), out);
}

void FitProblem::normalProduct(const double* u, const double* v, double* out) {
    // jacobianVector's map of v onto heights, then jacobianTransposeVector's map back: the same
    // bits as the two calls.
    const std::vector<double>& h = heightsAt(u);
    directionOnHeights(v);
    std::vector<double> product(h0_.size());
    fit_.residualNormalProduct(h.data(), scratch_.data(), product.data());
    backToCoordinates(product.data(), out);
}

}  // namespace caustic
