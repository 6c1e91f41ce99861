#include "caustic/optimize/gauss_newton.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "caustic/base/error.h"

namespace caustic {

namespace {

using Clock = std::chrono::steady_clock;

double dotOf(const std::vector<double>& a, const std::vector<double>& b) {
    double s = 0;
    for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
    return s;
}
double normOf(const std::vector<double>& a) {
    return std::sqrt(dotOf(a, a));
}

// The CG path of one step: the iterates z_k and H z_k (H = J^T J), from z_0 = 0. Any point on
// the polyline through them is a Steihaug step for a smaller radius.
struct CgPath {
    std::vector<std::vector<double>> z, hz;
};

// The point of the path at distance `radius` from 0 (the path's |z| grows monotonically), with
// H times it; the end of the path if it is shorter.
void pointOnPath(const CgPath& path, double radius, std::vector<double>& z,
                 std::vector<double>& hz) {
    const std::size_t n = path.z.size();
    z = path.z[n - 1];
    hz = path.hz[n - 1];
    for (std::size_t k = 1; k < n; ++k) {
        if (normOf(path.z[k]) < radius) continue;
        // |a + t (b - a)| = radius for t in [0, 1].
        const std::vector<double>& a = path.z[k - 1];
        const std::vector<double>& b = path.z[k];
        std::vector<double> d(a.size());
        for (std::size_t i = 0; i < d.size(); ++i) d[i] = b[i] - a[i];
        const double dd = dotOf(d, d), ad = dotOf(a, d), aa = dotOf(a, a);
        const double t =
            dd > 0 ? (-ad + std::sqrt(std::max(0.0, ad * ad + dd * (radius * radius - aa)))) / dd
                   : 0.0;
        for (std::size_t i = 0; i < d.size(); ++i) {
            z[i] = a[i] + t * d[i];
            hz[i] = path.hz[k - 1][i] + t * (path.hz[k][i] - path.hz[k - 1][i]);
        }
        return;
    }
}

}  // namespace

OptimizerResult GaussNewtonOptimizer::run(LeastSquaresProblem& problem,
                                          const std::vector<double>& u0,
                                          const OptimizerCallbacks& cb,
                                          GaussNewtonStats* statsOut) {
    const GaussNewtonSettings& s = settings_;
    const auto t0 = Clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
    const int p = problem.dimension();
    const std::int64_t m = problem.residualCount();
    CAUSTIC_CHECK_EQ(static_cast<int>(u0.size()), p);
    const double n = static_cast<double>(m);
    GaussNewtonStats stats;
    std::int64_t evaluations = 0;  // renders and derivative passes, each counted as one

    std::vector<double> u = u0, r(m), rNew(m), g(p), hv(p), trial(p);
    double f = problem.residual(u.data(), r.data());
    ++evaluations;
    auto gradientAt = [&](const std::vector<double>& at, const std::vector<double>& res) {
        problem.jacobianTransposeVector(at.data(), res.data(), g.data());  // J^T r
        ++evaluations;
    };
    auto hessianTimes = [&](const std::vector<double>& v, std::vector<double>& out) {
        problem.normalProduct(u.data(), v.data(), out.data());  // J^T (J v)
        evaluations += 2;
    };
    gradientAt(u, r);

    OptimizerResult res;
    res.bestHeights = u;
    res.bestMse = f;
    res.stopReason = "iterations";
    auto report = [&](int step, double radius, double acceptance) {
        if (!cb.progress) return;
        ProgressRecord rec{};
        rec.iteration = step;
        rec.evaluations = evaluations;
        rec.mse = f;
        rec.bestMse = f;
        rec.ak = radius;
        rec.acceptance = acceptance;
        rec.seconds = elapsed();
        cb.progress(rec, u);
    };

    double radius = s.initialRadius;
    if (!(radius > 0)) {
        // The Cauchy step: the minimiser of the model along -g, t = |g|^2 / (g . H g).
        hessianTimes(g, hv);
        const double gg = dotOf(g, g), ghg = dotOf(g, hv);
        radius = ghg > 0 ? gg / ghg * std::sqrt(gg) : 1.0;
    }
    stats.initialRadius = radius;
    const double radiusFloor = s.minRadius * (normOf(u) + radius);
    report(0, radius, 1.0);

    int quiet = 0;  // accepted steps in a row with a small relative decrease
    CgPath path;
    bool haveSolve = false;
    for (int step = 1; step <= s.iterations; ++step) {
        if (cb.cancelled && cb.cancelled()) {
            res.cancelled = true;
            res.stopReason = "cancelled";
            break;
        }
        if (s.maxSeconds > 0 && elapsed() > s.maxSeconds) {
            res.stopReason = "time budget";
            break;
        }
        const double gNorm = normOf(g);
        if (!(gNorm > 0)) {
            res.stopReason = "converged";
            break;
        }
        // Steihaug-Toint CG on H z = -g within the radius (solved once per point; a rejected
        // step reuses the path at a smaller radius).
        if (!haveSolve) {
            path.z.assign(1, std::vector<double>(p, 0.0));
            path.hz.assign(1, std::vector<double>(p, 0.0));
            std::vector<double> z(p, 0.0), hz(p, 0.0), resid(p), d(p), hd(p);
            for (int i = 0; i < p; ++i) resid[i] = d[i] = -g[i];
            double rr = dotOf(resid, resid);
            for (int k = 0; k < s.cgIterations; ++k) {
                hessianTimes(d, hd);
                ++stats.cgIterations;
                const double dhd = dotOf(d, hd);
                if (!(dhd > 0)) break;  // no curvature along d (J d = 0): the path ends here
                const double alpha = rr / dhd;
                for (int i = 0; i < p; ++i) {
                    z[i] += alpha * d[i];
                    hz[i] += alpha * hd[i];
                    resid[i] -= alpha * hd[i];
                }
                path.z.push_back(z);
                path.hz.push_back(hz);
                // Past the radius the path is cut there anyway.
                if (normOf(z) >= radius) break;
                const double rrNew = dotOf(resid, resid);
                if (std::sqrt(rrNew) <= s.cgTolerance * gNorm) break;
                const double beta = rrNew / rr;
                rr = rrNew;
                for (int i = 0; i < p; ++i) d[i] = resid[i] + beta * d[i];
            }
            haveSolve = true;
        }
        std::vector<double> z, hz;
        pointOnPath(path, radius, z, hz);
        const double zNorm = normOf(z);
        // Predicted decrease of |r|^2: -(2 g.z + z.Hz).
        const double predicted = -(2 * dotOf(g, z) + dotOf(z, hz));
        ++stats.steps;
        if (!(zNorm > 0) || !(predicted > 0)) {
            res.stopReason = "converged";
            break;
        }
        for (int i = 0; i < p; ++i) trial[i] = u[i] + z[i];
        const double fNew = problem.residual(trial.data(), rNew.data());
        ++evaluations;
        const double actual = (f - fNew) * n;
        const double rho = std::isfinite(fNew) ? actual / predicted : -1.0;
        const bool accept = rho > s.acceptRatio && fNew < f;
        const bool atRadius = zNorm >= 0.99 * radius;
        if (rho < 0.25)
            radius = 0.25 * zNorm;
        else if (rho > 0.75 && atRadius)
            radius = 2 * radius;
        if (accept) {
            ++stats.accepted;
            const double decrease = (f - fNew) / f;
            quiet = decrease < s.relativeTolerance ? quiet + 1 : 0;
            u.swap(trial);
            r.swap(rNew);
            f = fNew;
            gradientAt(u, r);
            haveSolve = false;
            res.bestHeights = u;
            res.bestMse = f;
        }
        res.iterations = step;
        report(step, radius, double(stats.accepted) / stats.steps);
        if (quiet >= s.patience) {
            res.stopReason = "converged";
            break;
        }
        if (radius < radiusFloor) {
            res.stopReason = "converged";
            break;
        }
    }
    stats.finalRadius = radius;
    res.finalHeights = u;
    res.finalMse = f;
    res.evaluations = evaluations;
    res.seconds = elapsed();
    if (statsOut) *statsOut = stats;
    return res;
}

}  // namespace caustic
