// A Gauss-Newton preconditioner for the optimizers: coordinates in which the objective's
// curvature is about the same in every direction.
//
// The MSE objective is a least-squares fit, f(h) = |R(h) - T|^2 / N, with Gauss-Newton
// Hessian H = 2 J^T J / N, J = dR/dh the Jacobian of the image with respect to the control
// heights. In the coordinates u of theta = theta0 + M u with M = V (Lambda + mu)^(-1/2) V^T
// (H = V Lambda V^T), every mode of H has curvature ~1: the slow, nearly flat height modes
// (the outer control points, large-scale tilts) no longer crawl while the stiff ones limit
// the step. mu = regularization * lambda_max keeps the unobservable modes (a constant height
// offset, say) from being amplified without bound. M is scaled so that a unit step in u moves
// a typical height by 1 mm (Parametrization::typicalGain == 1).
//
// J comes from central finite differences of the rendered images, 2 * nx*ny renders in
// batches: a calibration cost, paid again at every refresh.
#pragma once

#include <vector>

#include "caustic/optimize/multires.h"
#include "caustic/render/renderer.h"

namespace caustic {

// theta = theta0 + M u for a dense rows x cols matrix M (row-major). Plain data: Eigen stays
// inside the implementation, so no Eigen type crosses a library boundary (its alignment
// depends on each translation unit's instruction set).
class DenseParametrization final : public Parametrization {
  public:
    DenseParametrization(int rows, int cols, std::vector<double> rowMajor);
    int fineCount() const override { return rows_; }
    int dimension() const override { return cols_; }
    bool identity() const override { return false; }
    using Parametrization::apply;
    void apply(const double* theta0, const double* u, double* theta) const override;
    const std::vector<double>& matrix() const { return m_; }

  private:
    int rows_, cols_;
    std::vector<double> m_;
};

struct GaussNewtonInfo {
    double lambdaMin = 0, lambdaMax = 0;  // of J^T J / N (before regularization)
    double conditionNumber = 0;           // of the regularized curvature
    // The Gauss-Newton curvature's trace in the returned coordinates, tr(M^T H M) with
    // H = 2 J^T J / N (objective units per unit of u squared): the mean curvature D^T H D
    // along Bernoulli directions D that SPSA's gain is measured against.
    double curvatureTrace = 0;
    int renders = 0;
    double gramSeconds = 0;   // wall time of J^T J: the renders and the product
    double solveSeconds = 0;  // its eigen-decomposition and M
};

// M (p x p, row-major) at heights theta (mm) with finite-difference probe hMm; regularization
// relative to the largest eigenvalue.
DenseParametrization gaussNewtonPreconditioner(Renderer& renderer, const std::vector<double>& theta,
                                               double hMm, double regularization,
                                               GaussNewtonInfo* info = nullptr);

}  // namespace caustic
