// Matrix-free Gauss-Newton with a trust region (Steihaug-Toint conjugate gradients): the
// design engine's gradient method for the least-squares image fit (least_squares.h).
//
// Each step minimises the linearised fit |r + J d|^2 over |d| <= radius by conjugate
// gradients on J^T J d = -J^T r, every product J^T (J p) one tangent and one adjoint pass (no
// matrix is formed), stopping early at the radius, after cgIterations or once the normal
// equations' residual has fallen by cgTolerance. The step is taken only if the objective,
// rendered at the new point, falls (rho = actual / predicted decrease > acceptRatio), so no
// accepted step makes things worse. The radius shrinks to a quarter of a rejected step
// (rho < 0.25; the CG path is kept, so a rejection costs one render, not a new solve) and
// doubles after a good step that reached it (rho > 0.75). The first radius is the length of
// the Cauchy step (the minimiser along the gradient), so it fits the scene's scale by itself.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "caustic/optimize/least_squares.h"
#include "caustic/optimize/optimizer.h"

namespace caustic {

struct GaussNewtonSettings {
    int iterations = 100;      // outer steps at most
    int cgIterations = 10;     // conjugate-gradient iterations per step at most
    double cgTolerance = 0.1;  // relative residual of the normal equations that ends CG
    double acceptRatio = 1e-4;
    // Stop once `patience` accepted steps in a row each lowered f by less than this share.
    double relativeTolerance = 1e-3;
    int patience = 3;
    double initialRadius = NAN;  // in the coordinates u; NaN: the Cauchy step's length
    double minRadius = 1e-9;     // stop below this radius (relative to |u| + the first radius)
    double maxSeconds = 0;       // wall-time budget; 0: none
};

struct GaussNewtonStats {
    int steps = 0, accepted = 0;
    int cgIterations = 0;  // all steps together
    double initialRadius = 0, finalRadius = 0;
};

class GaussNewtonOptimizer {
  public:
    explicit GaussNewtonOptimizer(GaussNewtonSettings s) : settings_(s) {}

    // From u0; callbacks.progress gets a record after every step (iteration = steps so far,
    // mse = the problem's f, ak = the radius), callbacks.cancelled is polled each step.
    OptimizerResult run(LeastSquaresProblem& problem, const std::vector<double>& u0,
                        const OptimizerCallbacks& callbacks, GaussNewtonStats* stats = nullptr);

    const GaussNewtonSettings& settings() const { return settings_; }

  private:
    GaussNewtonSettings settings_;
};

}  // namespace caustic
