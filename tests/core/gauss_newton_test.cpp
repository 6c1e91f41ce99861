// The gradient methods' pieces: the coarse subspace (subspace.h), Gauss-Newton with its trust
// region (gauss_newton.h) and L-BFGS (lbfgs.h) on least-squares problems with known minima.
#include "caustic/optimize/gauss_newton.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "caustic/optimize/lbfgs.h"
#include "caustic/optimize/subspace.h"
#include "caustic/scene/surface.h"
#include "test_vectors.h"

namespace caustic {
namespace {

using test::dotProduct;
using test::randomVector;

TEST(Subspace, TransposeIsTheAdjoint) {
    for (auto [n, m] : {std::pair{12, 8}, {64, 11}, {16, 16}, {9, 4}}) {
        const CoarseSubspace q(n, n + 3, m, m + 1);
        const std::vector<double> u = randomVector(q.coarseCount(), 1);
        const std::vector<double> g = randomVector(q.fineCount(), 2);
        std::vector<double> qu(q.fineCount()), qtg(q.coarseCount());
        q.apply(u.data(), qu.data());
        q.applyTranspose(g.data(), qtg.data());
        EXPECT_NEAR(dotProduct(qu, g), dotProduct(u, qtg), 1e-12 * q.fineCount()) << n << " " << m;
    }
}

TEST(Subspace, FineSurfaceFollowsTheCoarseOne) {
    // The fine grid's heights Q u make a surface that follows the coarse spline of heights u:
    // exactly for a plane (the quasi-interpolant reproduces it), closely for a smooth bump.
    const Aperture ap{-40, 40, -30, 30};
    const int n = 34, m = 8;
    Surface coarse(ap, m, m, std::vector<double>(m * m, 0.0));
    const CoarseSubspace q(n, n, m, m);
    auto check = [&](auto f, double tol) {
        coarse.fitFunction(f);
        std::vector<double> h(n * n);
        q.apply(coarse.heightsMm().data(), h.data());
        const Surface fine(ap, n, n, h);
        double worst = 0, scale = 0;
        for (double x = -40; x <= 40; x += 2.5)
            for (double y = -30; y <= 30; y += 2.5) {
                worst = std::max(worst, std::fabs(fine.heightAt(x, y) - coarse.heightAt(x, y)));
                scale = std::max(scale, std::fabs(coarse.heightAt(x, y)));
            }
        EXPECT_LT(worst, tol * scale);
    };
    check([](double x, double y) { return 0.3 + 0.01 * x - 0.02 * y; }, 1e-12);
    check([](double x, double y) { return std::exp(-(x * x + y * y) / 800.0); }, 2e-3);
}

// A least-squares problem from a residual function with a finite-difference-free Jacobian
// given by the caller.
class Residuals final : public LeastSquaresProblem {
  public:
    using Fn = std::function<void(const double* u, double* r, double* jac)>;  // jac: m x p
    Residuals(int p, int m, Fn f) : p_(p), m_(m), f_(std::move(f)) {}
    int dimension() const override { return p_; }
    std::int64_t residualCount() const override { return m_; }
    double residual(const double* u, double* r) override {
        std::vector<double> rr(m_), j(std::size_t(m_) * p_);
        f_(u, rr.data(), j.data());
        ++evaluations;
        double s = 0;
        for (int k = 0; k < m_; ++k) {
            s += rr[k] * rr[k];
            if (r) r[k] = rr[k];
        }
        return s / m_;
    }
    void values(const double* u, int batch, double* f) override {
        for (int b = 0; b < batch; ++b) f[b] = residual(u + b * p_, nullptr);
    }
    void jacobianVector(const double* u, const double* v, double* out) override {
        std::vector<double> rr(m_), j(std::size_t(m_) * p_);
        f_(u, rr.data(), j.data());
        for (int k = 0; k < m_; ++k) {
            out[k] = 0;
            for (int i = 0; i < p_; ++i) out[k] += j[std::size_t(k) * p_ + i] * v[i];
        }
    }
    void jacobianTransposeVector(const double* u, const double* w, double* out) override {
        std::vector<double> rr(m_), j(std::size_t(m_) * p_);
        f_(u, rr.data(), j.data());
        for (int i = 0; i < p_; ++i) {
            out[i] = 0;
            for (int k = 0; k < m_; ++k) out[i] += j[std::size_t(k) * p_ + i] * w[k];
        }
    }
    int evaluations = 0;

  private:
    int p_, m_;
    Fn f_;
};

// Rosenbrock as least squares: r = (10 (u1 - u0^2), 1 - u0), minimum 0 at (1, 1).
Residuals rosenbrock() {
    return Residuals(2, 2, [](const double* u, double* r, double* j) {
        r[0] = 10 * (u[1] - u[0] * u[0]);
        r[1] = 1 - u[0];
        j[0] = -20 * u[0];
        j[1] = 10;
        j[2] = -1;
        j[3] = 0;
    });
}

TEST(GaussNewton, SolvesRosenbrockAndNeverMakesThingsWorse) {
    Residuals problem = rosenbrock();
    std::vector<double> seen;
    OptimizerCallbacks cb;
    cb.progress = [&](const ProgressRecord& r, const std::vector<double>&) {
        seen.push_back(r.mse);
    };
    GaussNewtonSettings s;
    s.iterations = 200;
    s.relativeTolerance = 0;  // run to the stationary point
    GaussNewtonStats stats;
    const OptimizerResult r = GaussNewtonOptimizer(s).run(problem, {-1.2, 1.0}, cb, &stats);
    EXPECT_NEAR(r.bestHeights[0], 1.0, 1e-6);
    EXPECT_NEAR(r.bestHeights[1], 1.0, 1e-6);
    EXPECT_LT(r.bestMse, 1e-12);
    ASSERT_GT(seen.size(), 2u);
    for (std::size_t k = 1; k < seen.size(); ++k) EXPECT_LE(seen[k], seen[k - 1]) << k;
    // The valley bends: some steps are refused and the radius adapts.
    EXPECT_LT(stats.accepted, stats.steps);
}

TEST(GaussNewton, LinearLeastSquaresReachTheNormalEquationsSolution) {
    // r = A u - b: the Gauss-Newton model is exact, so with room enough (the first radius is
    // the Cauchy step's; the radius doubles after a good step) CG solves it in a few steps.
    const int p = 6, m = 10;
    const std::vector<double> a = randomVector(std::size_t(m) * p, 3), b = randomVector(m, 4);
    Residuals problem(p, m, [&](const double* u, double* r, double* j) {
        for (int k = 0; k < m; ++k) {
            r[k] = -b[k];
            for (int i = 0; i < p; ++i) {
                r[k] += a[std::size_t(k) * p + i] * u[i];
                j[std::size_t(k) * p + i] = a[std::size_t(k) * p + i];
            }
        }
    });
    GaussNewtonSettings s;
    s.cgIterations = p;
    s.cgTolerance = 1e-12;
    s.relativeTolerance = 0;
    s.iterations = 30;
    const OptimizerResult r = GaussNewtonOptimizer(s).run(problem, std::vector<double>(p, 0.0), {});
    // The normal equations' solution.
    std::vector<double> g(p);
    std::vector<double> res(m);
    problem.residual(r.bestHeights.data(), res.data());
    problem.jacobianTransposeVector(r.bestHeights.data(), res.data(), g.data());
    EXPECT_LT(std::sqrt(dotProduct(g, g)), 1e-9);
}

TEST(GaussNewton, StopsWhereTheGradientVanishes) {
    Residuals problem = rosenbrock();
    const OptimizerResult r = GaussNewtonOptimizer({}).run(problem, {1.0, 1.0}, {});
    EXPECT_EQ(r.stopReason, "converged");
    EXPECT_EQ(r.iterations, 0);
    EXPECT_EQ(r.bestMse, 0.0);
}

TEST(GaussNewton, CancelledRunKeepsItsBest) {
    Residuals problem = rosenbrock();
    int calls = 0;
    OptimizerCallbacks cb;
    cb.cancelled = [&] { return ++calls > 3; };
    const OptimizerResult r = GaussNewtonOptimizer({}).run(problem, {-1.2, 1.0}, cb);
    EXPECT_TRUE(r.cancelled);
    EXPECT_EQ(r.stopReason, "cancelled");
    EXPECT_LE(r.bestMse, problem.residual(std::vector<double>{-1.2, 1.0}.data(), nullptr));
}

TEST(Lbfgs, SolvesRosenbrock) {
    if (!lbfgsAvailable()) GTEST_SKIP() << "this build has no NLopt";
    Residuals problem = rosenbrock();
    LbfgsSettings s;
    s.evaluations = 500;
    s.relativeTolerance = 1e-14;
    const OptimizerResult r = runLbfgs(problem, {-1.2, 1.0}, s, {});
    EXPECT_NEAR(r.bestHeights[0], 1.0, 1e-4);
    EXPECT_NEAR(r.bestHeights[1], 1.0, 1e-4);
}

TEST(Lbfgs, SolvesADimRosenbrockToo) {
    // The same problem with residuals a million times smaller (an MSE 1e-12 times smaller, as
    // a dim scene's): the search must not take the small values and gradients for convergence.
    if (!lbfgsAvailable()) GTEST_SKIP() << "this build has no NLopt";
    Residuals problem(2, 2, [](const double* u, double* r, double* j) {
        const double k = 1e-6;
        r[0] = k * 10 * (u[1] - u[0] * u[0]);
        r[1] = k * (1 - u[0]);
        j[0] = k * -20 * u[0];
        j[1] = k * 10;
        j[2] = k * -1;
        j[3] = 0;
    });
    LbfgsSettings s;
    s.evaluations = 500;
    s.relativeTolerance = 1e-14;
    const OptimizerResult r = runLbfgs(problem, {-1.2, 1.0}, s, {});
    EXPECT_NEAR(r.bestHeights[0], 1.0, 1e-4);
    EXPECT_NEAR(r.bestHeights[1], 1.0, 1e-4);
}

}  // namespace
}  // namespace caustic
