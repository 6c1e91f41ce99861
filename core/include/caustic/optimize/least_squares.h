// A nonlinear least-squares problem in optimizer coordinates u, as the gradient methods see
// it: f(u) = |r(u)|^2 / N with the residual's Jacobian products. FitProblem is the design's
// instance: ImageFit's residual at heights h = h0 + Q u, Q the identity or a coarse subspace
// (subspace.h).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "caustic/optimize/image_fit.h"
#include "caustic/optimize/subspace.h"

namespace caustic {

class LeastSquaresProblem {
  public:
    virtual ~LeastSquaresProblem() = default;
    virtual int dimension() const = 0;
    virtual std::int64_t residualCount() const = 0;
    // f(u) = |r|^2 / N; r (residualCount values) may be null.
    virtual double residual(const double* u, double* r) = 0;
    // f of `batch` points (batch * dimension() values), in one batch where the renderer can.
    virtual void values(const double* u, int batch, double* f) = 0;
    // out = J v (residualCount values) and out = J^T w (dimension values), J = dr/du at u.
    virtual void jacobianVector(const double* u, const double* v, double* out) = 0;
    virtual void jacobianTransposeVector(const double* u, const double* w, double* out) = 0;
    // out = J^T J v (dimension values): Gauss-Newton's matrix times v. This version calls the
    // two products in turn; FitProblem has the renderer fuse them (ImageFit's normal product).
    virtual void normalProduct(const double* u, const double* v, double* out);

    // f and its gradient 2/N J^T r.
    double valueAndGradient(const double* u, double* gradient);
};

class FitProblem final : public LeastSquaresProblem {
  public:
    // The fit at heights h0 + P Q u; subspace null: Q = I. meanWeights empty: P = I; else the
    // weights w of the aperture's mean height (multires.h's meanHeightWeights) and P d =
    // d - (w . d) 1, which keeps the mean height of h0 (a water surface's volume).
    FitProblem(ImageFit& fit, std::vector<double> h0,
               std::shared_ptr<const CoarseSubspace> subspace = nullptr,
               std::vector<double> meanWeights = {});

    int dimension() const override;
    std::int64_t residualCount() const override { return fit_.residualCount(); }
    double residual(const double* u, double* r) override;
    void values(const double* u, int batch, double* f) override;
    void jacobianVector(const double* u, const double* v, double* out) override;
    void jacobianTransposeVector(const double* u, const double* w, double* out) override;
    void normalProduct(const double* u, const double* v, double* out) override;

    // h0 + Q u.
    std::vector<double> heights(const double* u) const;
    ImageFit& fit() { return fit_; }
    // Wall seconds spent so far mapping between u and heights (the subspace's Q, Q^T, P).
    double subspaceSeconds() const { return subspaceSeconds_; }

  private:
    ImageFit& fit_;
    std::vector<double> h0_;
    std::shared_ptr<const CoarseSubspace> subspace_;
    std::vector<double> meanWeights_;
    std::vector<double> scratch_;
    mutable double subspaceSeconds_ = 0;
    // heights(u) of the last point the products were taken at (a Gauss-Newton step takes its CG
    // products at one point).
    std::vector<double> lastU_, lastHeights_;
    const std::vector<double>& heightsAt(const double* u);

    void keepMean(double* d) const;           // d = P d
    void keepMeanTranspose(double* g) const;  // g = P^T g
    // scratch_ = P Q v (a direction in u onto the heights), and out = Q^T P^T g (g overwritten).
    void directionOnHeights(const double* v);
    void backToCoordinates(double* g, double* out) const;
};

}  // namespace caustic
