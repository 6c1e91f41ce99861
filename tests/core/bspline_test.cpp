#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "caustic/scene/surface.h"

namespace caustic {
namespace {

Surface randomSurface(int nx, int ny, unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 2.0);
    std::vector<double> h(std::size_t(nx) * ny);
    for (double& v : h) v = n(rng);
    return Surface({-30, 50, -20, 40}, nx, ny, h);
}

TEST(BSpline, PartitionOfUnity) {
    for (double t = 0; t <= 1.0; t += 1.0 / 64) {
        double b[4], db[4], d2b[4];
        cubicBasis(t, b, db);
        cubicBasisSecond(t, d2b);
        EXPECT_NEAR(b[0] + b[1] + b[2] + b[3], 1.0, 1e-15);
        EXPECT_NEAR(db[0] + db[1] + db[2] + db[3], 0.0, 1e-15);
        EXPECT_NEAR(d2b[0] + d2b[1] + d2b[2] + d2b[3], 0.0, 1e-14);
        for (double v : b) EXPECT_GE(v, 0.0);
    }
}

TEST(BSpline, BasisDerivativesMatchFiniteDifferences) {
    const double e = 1e-6;
    for (double t = 0.01; t < 1.0; t += 0.07) {
        double b[4], d[4], bp[4], dp[4], bm[4], dm[4], d2[4];
        cubicBasis(t, b, d);
        cubicBasis(t + e, bp, dp);
        cubicBasis(t - e, bm, dm);
        cubicBasisSecond(t, d2);
        for (int i = 0; i < 4; ++i) {
            EXPECT_NEAR((bp[i] - bm[i]) / (2 * e), d[i], 1e-8);
            EXPECT_NEAR((dp[i] - dm[i]) / (2 * e), d2[i], 1e-7);
        }
    }
}

TEST(BSpline, SurfaceDerivativesMatchFiniteDifferences) {
    const Surface s = randomSurface(9, 7, 3);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> ux(-29, 49), uy(-19, 39);
    const double e = 1e-5;
    for (int k = 0; k < 200; ++k) {
        const double x = ux(rng), y = uy(rng);
        const HeightDerivatives d = s.evaluate(x, y);
        const HeightDerivatives px = s.evaluate(x + e, y), mx = s.evaluate(x - e, y);
        const HeightDerivatives py = s.evaluate(x, y + e), my = s.evaluate(x, y - e);
        EXPECT_NEAR((px.z - mx.z) / (2 * e), d.zx, 1e-7);
        EXPECT_NEAR((py.z - my.z) / (2 * e), d.zy, 1e-7);
        EXPECT_NEAR((px.zx - mx.zx) / (2 * e), d.zxx, 1e-6);
        EXPECT_NEAR((py.zy - my.zy) / (2 * e), d.zyy, 1e-6);
        EXPECT_NEAR((py.zx - my.zx) / (2 * e), d.zxy, 1e-6);
    }
}

TEST(BSpline, SecondDerivativesContinuousAcrossSpans) {
    const Surface s = randomSurface(10, 10, 11);
    const SurfaceGrid& g = s.grid();
    const double e = 1e-9;
    for (int i = 1; i < g.spansX(); ++i) {
        const double x = g.x0Mm + i * g.hxMm;
        for (double y = -19.5; y < 40; y += 3.3) {
            const HeightDerivatives l = s.evaluate(x - e, y), r = s.evaluate(x + e, y);
            EXPECT_NEAR(l.z, r.z, 1e-8);
            EXPECT_NEAR(l.zx, r.zx, 1e-7);
            EXPECT_NEAR(l.zxx, r.zxx, 1e-6);  // C2: the second derivative has no jump
        }
    }
}

TEST(BSpline, SpanEvaluationMatchesSurfaceEvaluation) {
    const Surface s = randomSurface(8, 6, 2);
    const SurfaceGrid& g = s.grid();
    for (int pj = 0; pj < g.spansY(); ++pj)
        for (int pi = 0; pi < g.spansX(); ++pi)
            for (double u : {0.1, 0.5, 0.93})
                for (double v : {0.2, 0.77}) {
                    const SpanSample<double> sp =
                        evalSpan<double>(s.heightsMm().data() + pj * g.nx + pi, g.nx, u, v);
                    const HeightDerivatives d =
                        s.evaluate(g.x0Mm + (pi + u) * g.hxMm, g.y0Mm + (pj + v) * g.hyMm);
                    EXPECT_NEAR(sp.z, d.z, 1e-12);
                    EXPECT_NEAR(sp.zu / g.hxMm, d.zx, 1e-12);
                    EXPECT_NEAR(sp.zv / g.hyMm, d.zy, 1e-12);
                }
}

TEST(BSpline, GridEvaluationMatchesPointEvaluation) {
    // Irregular coordinates, span borders and points beyond the aperture (the border spans'
    // polynomials continued, as heightAt does).
    const Surface s = randomSurface(9, 7, 3);
    const std::vector<double> xs{-35, -30, -12.3, 0, 10, 19.99, 20, 41.7, 50, 55};
    const std::vector<double> ys{-20, -25, -3.3, 0, 13.3, 26.7, 40, 44};
    const std::vector<double> z = s.heightsOnGrid(xs, ys);
    ASSERT_EQ(z.size(), xs.size() * ys.size());
    for (std::size_t r = 0; r < ys.size(); ++r)
        for (std::size_t c = 0; c < xs.size(); ++c)
            EXPECT_NEAR(z[r * xs.size() + c], s.heightAt(xs[c], ys[r]), 1e-12)
                << xs[c] << ", " << ys[r];
}

TEST(BSpline, PowerFormMatchesBasisForm) {
    // The renderers' power form of a span is the same polynomial as the basis-weighted sum,
    // derivatives included, at heights far from zero as well as near it, and in a frame
    // (heights relative to zFrameMm) as well as without one.
    for (const double offsetMm : {0.0, 250.0})
        for (const double frameMm : {0.0, 256.0}) {
            Surface s = randomSurface(7, 9, 4);
            for (double& h : s.heightsMm()) h += offsetMm;
            const SurfaceGrid& g = s.grid();
            for (int pj = 0; pj < g.spansY(); ++pj)
                for (int pi = 0; pi < g.spansX(); ++pi) {
                    const double* c = s.heightsMm().data() + pj * g.nx + pi;
                    SpanPoly<double> poly;
                    makeSpanPoly(c, g.nx, frameMm, poly);
                    for (double u : {0.0, 0.13, 0.5, 0.88, 1.0})
                        for (double v : {0.0, 0.31, 0.69, 1.0}) {
                            const SpanSample<double> ref = evalSpan<double>(c, g.nx, u, v);
                            const SpanSample<double> pf = evalSpanPoly(poly, u, v);
                            EXPECT_NEAR(pf.z, ref.z - frameMm, 1e-12 * (1.0 + offsetMm));
                            EXPECT_NEAR(pf.zu, ref.zu, 1e-12);
                            EXPECT_NEAR(pf.zv, ref.zv, 1e-12);
                        }
                }
        }
}

TEST(BSpline, FloatPowerFormInTheFrameKeepsItsResolutionFarFromZero) {
    // 100 m above the origin a float height resolves 8e-3 mm. Taken into the frame in double
    // before the coefficients are rounded, the float power form resolves the surface as it
    // would near z = 0 (~1e-6 mm for heights of tens of mm).
    Surface s = randomSurface(7, 9, 5);
    for (double& h : s.heightsMm()) h += 1e5;
    const SurfaceGrid& g = s.grid();
    const double frameMm = frameCoordinateMm(1e5, 80.0);
    ASSERT_LT(std::fabs(1e5 - frameMm), 100.0);
    for (int pj = 0; pj < g.spansY(); ++pj)
        for (int pi = 0; pi < g.spansX(); ++pi) {
            const double* c = s.heightsMm().data() + pj * g.nx + pi;
            SpanPoly<float> poly;
            makeSpanPoly(c, g.nx, frameMm, poly);
            for (float u : {0.0f, 0.13f, 0.5f, 0.88f, 1.0f})
                for (float v : {0.0f, 0.31f, 0.69f, 1.0f}) {
                    const SpanSample<double> ref = evalSpan<double>(c, g.nx, u, v);
                    const SpanSample<float> pf = evalSpanPoly(poly, u, v);
                    EXPECT_NEAR(pf.z, ref.z - frameMm, 5e-5);
                    EXPECT_NEAR(pf.zu, ref.zu, 1e-5);
                    EXPECT_NEAR(pf.zv, ref.zv, 1e-5);
                }
        }
}

TEST(BSpline, QuasiInterpolantReproducesCubics) {
    Surface s({-10, 10, 0, 30}, 9, 11, {});
    auto f = [](double x, double y) {
        return 0.3 + 0.01 * x - 0.002 * x * x + 1e-4 * x * x * x + 0.02 * y * y - 3e-4 * y * y * y +
               1e-4 * x * y;
    };
    s.fitFunction(f);
    for (double x = -10; x <= 10; x += 0.37)
        for (double y = 0; y <= 30; y += 0.61) EXPECT_NEAR(s.heightAt(x, y), f(x, y), 1e-12);
}

TEST(BSpline, GrevillePlacementMakesXLinear) {
    // A surface whose control heights equal their x coordinate is the plane z = x.
    Surface s({2, 7, -1, 1}, 12, 5, {});
    for (int j = 0; j < 5; ++j)
        for (int i = 0; i < 12; ++i) s.heightsMm()[j * 12 + i] = s.grid().controlXMm(i);
    for (double x = 2; x <= 7; x += 0.1) {
        EXPECT_NEAR(s.heightAt(x, 0.3), x, 1e-12);
        EXPECT_NEAR(s.evaluate(x, 0.3).zx, 1.0, 1e-12);
    }
}

}  // namespace
}  // namespace caustic
