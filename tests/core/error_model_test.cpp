// The error models: distributions, spatial correlation, reproducibility, surface errors.
#include "caustic/scene/error_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace caustic {
namespace {

SurfaceGrid grid(int nx, int ny, double hx, double hy) {
    SurfaceGrid g;
    g.nx = nx;
    g.ny = ny;
    g.x0Mm = 0;
    g.y0Mm = 0;
    g.hxMm = hx;
    g.hyMm = hy;
    return g;
}

struct Moments {
    double mean = 0, var = 0, lo = 1e300, hi = -1e300, lag1 = 0;
};

Moments moments(const ErrorFieldSampler& s, int trials) {
    const SurfaceGrid& g = s.grid();
    const std::size_t n = std::size_t(g.nx) * g.ny;
    std::vector<double> e(n);
    double sum = 0, sum2 = 0, lag = 0;
    std::size_t count = 0, lagCount = 0;
    Moments m;
    for (int t = 0; t < trials; ++t) {
        s.unitField(t, e.data());
        for (int j = 0; j < g.ny; ++j)
            for (int i = 0; i < g.nx; ++i) {
                const double v = e[std::size_t(j) * g.nx + i];
                sum += v;
                sum2 += v * v;
                m.lo = std::min(m.lo, v);
                m.hi = std::max(m.hi, v);
                ++count;
                if (i + 1 < g.nx) {
                    lag += v * e[std::size_t(j) * g.nx + i + 1];
                    ++lagCount;
                }
            }
    }
    m.mean = sum / double(count);
    m.var = sum2 / double(count) - m.mean * m.mean;
    m.lag1 = lag / double(lagCount) / m.var;
    return m;
}

TEST(ErrorModel, UniformErrorsStayWithinThePrecisionWithVarianceOneThird) {
    const ErrorFieldSampler s(grid(32, 32, 2, 2), {ErrorModelKind::Uniform, 10}, 3);
    const Moments m = moments(s, 100);  // 102,400 values
    EXPECT_GE(m.lo, -1.0);
    EXPECT_LT(m.hi, 1.0);
    EXPECT_GT(m.hi, 0.999);
    EXPECT_LT(m.lo, -0.999);
    EXPECT_NEAR(m.mean, 0.0, 4 * std::sqrt(1.0 / 3.0 / 102400));
    EXPECT_NEAR(m.var, 1.0 / 3.0, 0.01);
    EXPECT_NEAR(m.lag1, 0.0, 0.02);  // independent neighbours
}

TEST(ErrorModel, GaussianErrorsHaveUnitVarianceAndNormalTails) {
    const ErrorFieldSampler s(grid(32, 32, 2, 2), {ErrorModelKind::Gaussian, 10}, 3);
    const SurfaceGrid& g = s.grid();
    std::vector<double> e(std::size_t(g.nx) * g.ny);
    double sum2 = 0, beyond2 = 0;
    std::size_t n = 0;
    for (int t = 0; t < 100; ++t) {
        s.unitField(t, e.data());
        for (double v : e) {
            sum2 += v * v;
            beyond2 += std::fabs(v) > 2.0 ? 1 : 0;
            ++n;
        }
    }
    EXPECT_NEAR(sum2 / double(n), 1.0, 0.015);
    // P(|z| > 2) = 0.0455 for a standard normal; a uniform of unit variance would give 0.
    EXPECT_NEAR(beyond2 / double(n), 0.0455, 0.003);
    EXPECT_NEAR(moments(s, 100).lag1, 0.0, 0.02);
}

// Sample correlation of the correlated model at lags of k control points along x and y,
// against exp(-(k pitch / l)^2), with different pitches per axis.
TEST(ErrorModel, CorrelatedSampleCorrelationMatchesItsLength) {
    const double hx = 2.0, hy = 3.0;
    for (double lengthMm : {6.0, 3.0}) {
        const ErrorFieldSampler s(grid(40, 40, hx, hy), {ErrorModelKind::Correlated, lengthMm}, 11);
        const SurfaceGrid& g = s.grid();
        std::vector<double> e(std::size_t(g.nx) * g.ny);
        constexpr int kLags = 6;
        double cx[kLags + 1] = {}, cy[kLags + 1] = {};
        double nxc[kLags + 1] = {}, nyc[kLags + 1] = {};
        for (int t = 0; t < 300; ++t) {
            s.unitField(t, e.data());
            for (int j = 0; j < g.ny; ++j)
                for (int i = 0; i < g.nx; ++i) {
                    const double v = e[std::size_t(j) * g.nx + i];
                    for (int k = 0; k <= kLags; ++k) {
                        if (i + k < g.nx) {
                            cx[k] += v * e[std::size_t(j) * g.nx + i + k];
                            nxc[k] += 1;
                        }
                        if (j + k < g.ny) {
                            cy[k] += v * e[std::size_t(j + k) * g.nx + i];
                            nyc[k] += 1;
                        }
                    }
                }
        }
        for (int k = 0; k <= kLags; ++k) {
            const double rx = std::exp(-(k * hx / lengthMm) * (k * hx / lengthMm));
            const double ry = std::exp(-(k * hy / lengthMm) * (k * hy / lengthMm));
            EXPECT_NEAR(cx[k] / nxc[k], rx, 0.04) << "l " << lengthMm << " lag " << k << " in x";
            EXPECT_NEAR(cy[k] / nyc[k], ry, 0.04) << "l " << lengthMm << " lag " << k << " in y";
        }
    }
}

TEST(ErrorModel, ATrialsFieldDependsOnlyOnSeedAndTrial) {
    for (ErrorModelKind kind :
         {ErrorModelKind::Uniform, ErrorModelKind::Gaussian, ErrorModelKind::Correlated}) {
        const SurfaceGrid g = grid(12, 10, 2, 2);
        const ErrorFieldSampler a(g, {kind, 5}, 42), b(g, {kind, 5}, 42), c(g, {kind, 5}, 43);
        std::vector<double> x(120), y(120), z(120), w(120);
        b.unitField(6, w.data());  // draw order must not matter
        a.unitField(7, x.data());
        b.unitField(7, y.data());
        c.unitField(7, z.data());
        EXPECT_EQ(x, y) << errorModelName(kind);
        EXPECT_NE(x, z) << errorModelName(kind);
        EXPECT_NE(x, w) << errorModelName(kind);
    }
}

// Partition of unity: a constant control error c moves the surface by exactly c.
TEST(ErrorModel, SurfaceErrorOfAConstantFieldIsThatConstant) {
    const SurfaceGrid g = grid(10, 9, 2, 3);
    std::vector<double> e(90, -0.03);
    const SurfaceError se = surfaceError(g, e.data());
    EXPECT_NEAR(se.rmsMm, 0.03, 1e-15);
    EXPECT_NEAR(se.maxMm, 0.03, 1e-15);
}

// For independent control errors of variance s^2 the surface error has variance
// s^2 sum_a B_a(u)^2 sum_b B_b(v)^2 (cubic basis): averaged over the evaluation points.
TEST(ErrorModel, SurfaceErrorOfIndependentErrorsFollowsTheBasis) {
    const SurfaceGrid g = grid(24, 24, 2, 2);
    const ErrorFieldSampler s(g, {ErrorModelKind::Gaussian, 10}, 5);
    double expected = 0;
    for (int b = 0; b < 4; ++b)
        for (int a = 0; a < 4; ++a) {
            double bu[4], du[4], bv[4], dv[4];
            cubicBasis((a + 0.5) / 4, bu, du);
            cubicBasis((b + 0.5) / 4, bv, dv);
            double su = 0, sv = 0;
            for (int k = 0; k < 4; ++k) {
                su += bu[k] * bu[k];
                sv += bv[k] * bv[k];
            }
            expected += su * sv / 16;
        }
    const double sigma = 0.01;
    std::vector<double> e(24 * 24);
    double ms = 0;
    for (int t = 0; t < 200; ++t) {
        s.unitField(t, e.data());
        for (double& v : e) v *= sigma;
        const SurfaceError se = surfaceError(g, e.data());
        ms += se.rmsMm * se.rmsMm / 200;
    }
    EXPECT_NEAR(ms / (sigma * sigma), expected, 0.03 * expected);
    EXPECT_GT(expected, 0.2);  // about 0.23: the surface averages the control errors
    EXPECT_LT(expected, 0.3);
}

}  // namespace
}  // namespace caustic
