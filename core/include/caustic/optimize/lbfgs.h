// L-BFGS with a line search on the gradient of a least-squares problem (least_squares.h), from
// NLopt (its LD_LBFGS). An alternative to Gauss-Newton: one render and one adjoint pass per
// evaluation, no Jacobian products. Needs the build's NLopt (CAUSTIC_WITH_NLOPT); without it
// lbfgsAvailable() is false and runLbfgs raises InputError.
#pragma once

#include <vector>

#include "caustic/optimize/least_squares.h"
#include "caustic/optimize/optimizer.h"

namespace caustic {

struct LbfgsSettings {
    int evaluations = 300;            // value-and-gradient evaluations at most
    int memory = 10;                  // correction pairs kept
    double relativeTolerance = 1e-5;  // stop when f changes by less than this share
    double maxSeconds = 0;            // 0: none
    int reportEvery = 1;              // a progress record every N evaluations
};

bool lbfgsAvailable();

// From u0; the result's best point is the best evaluated one. callbacks.progress gets the
// current best every reportEvery evaluations (iteration = evaluations so far).
OptimizerResult runLbfgs(LeastSquaresProblem& problem, const std::vector<double>& u0,
                         const LbfgsSettings& settings, const OptimizerCallbacks& callbacks);

}  // namespace caustic
