#include "caustic/optimize/lbfgs.h"

#include <chrono>
#include <cmath>

#include "caustic/base/error.h"

#if CAUSTIC_HAVE_NLOPT
#include <nlopt.hpp>
#endif

namespace caustic {

bool lbfgsAvailable() {
    return CAUSTIC_HAVE_NLOPT != 0;
}

#if CAUSTIC_HAVE_NLOPT

OptimizerResult runLbfgs(LeastSquaresProblem& problem, const std::vector<double>& u0,
                         const LbfgsSettings& s, const OptimizerCallbacks& cb) {
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
    const int p = problem.dimension();
    CAUSTIC_CHECK_EQ(static_cast<int>(u0.size()), p);
    OptimizerResult res;
    res.bestHeights = u0;
    res.bestMse = INFINITY;
    int evaluations = 0;
    bool cancelled = false;
    nlopt::opt opt(nlopt::LD_LBFGS, static_cast<unsigned>(p));
    // NLopt's L-BFGS ends on an absolute gradient bound: a dim scene's MSE (1e-10) and its
    // gradient looked converged at the start. It minimises f / f(u0) instead, of order 1.
    double scale = 0;
    auto objective = [&](const std::vector<double>& u, std::vector<double>& grad) {
        std::vector<double> g(p);
        const double f = problem.valueAndGradient(u.data(), g.data());
        if (scale == 0) scale = f > 0 && std::isfinite(f) ? 1 / f : 1;
        if (!grad.empty())
            for (int i = 0; i < p; ++i) grad[i] = scale * g[i];
        ++evaluations;
        if (f < res.bestMse) {
            res.bestMse = f;
            res.bestHeights = u;
        }
        if (cb.progress && (evaluations % std::max(1, s.reportEvery) == 0)) {
            ProgressRecord r{};
            r.iteration = evaluations;
            r.evaluations = 2 * evaluations;  // a render and an adjoint pass each
            r.mse = f;
            r.bestMse = res.bestMse;
            r.acceptance = 1;
            r.seconds = elapsed();
            cb.progress(r, res.bestHeights);
        }
        if (cb.cancelled && cb.cancelled()) {
            cancelled = true;
            opt.force_stop();
        }
        return scale * f;
    };
    using Objective = decltype(objective);
    opt.set_min_objective([](const std::vector<double>& u, std::vector<double>& grad,
                             void* data) { return (*static_cast<Objective*>(data))(u, grad); },
                          &objective);
    opt.set_vector_storage(static_cast<unsigned>(s.memory));
    opt.set_maxeval(s.evaluations);
    opt.set_ftol_rel(s.relativeTolerance);
    if (s.maxSeconds > 0) opt.set_maxtime(s.maxSeconds);
    std::vector<double> u = u0;
    double f = 0;
    nlopt::result code = nlopt::FAILURE;
    try {
        code = opt.optimize(u, f);
    } catch (const nlopt::forced_stop&) {
        code = nlopt::FORCED_STOP;
    } catch (const nlopt::roundoff_limited&) {
        code = nlopt::ROUNDOFF_LIMITED;  // the line search found no decrease: converged
    }
    res.cancelled = cancelled;
    res.stopReason = cancelled                        ? "cancelled"
                     : code == nlopt::MAXEVAL_REACHED ? "iterations"
                     : code == nlopt::MAXTIME_REACHED ? "time budget"
                                                      : "converged";
    res.finalHeights = res.bestHeights;
    res.finalMse = res.bestMse;
    res.iterations = evaluations;
    res.evaluations = 2 * evaluations;
    res.seconds = elapsed();
    return res;
}

#else

OptimizerResult runLbfgs(LeastSquaresProblem&, const std::vector<double>&, const LbfgsSettings&,
                         const OptimizerCallbacks&) {
    throw InputError("", "/optimizer/method",
                     "expected a method this build has: \"lbfgs\" needs NLopt "
                     "(CAUSTIC_WITH_NLOPT); \"gauss-newton\" needs nothing");
}

#endif

}  // namespace caustic
