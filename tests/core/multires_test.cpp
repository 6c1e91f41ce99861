#include "caustic/optimize/multires.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "caustic/optimize/spsa.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/geometry_error.h"
#include "test_scenes.h"

namespace caustic {
namespace {

class Fn final : public BatchFunction {
  public:
    Fn(int d, std::function<double(const double*, std::uint32_t)> f) : d_(d), f_(std::move(f)) {}
    int dimension() const override { return d_; }
    void setSampleSeed(std::uint32_t s) override { seed_ = s; }

  protected:
    void evaluateBatch(const double* x, int batch, double* out) override {
        for (int b = 0; b < batch; ++b) out[b] = f_(x + std::size_t(b) * d_, seed_);
    }

  private:
    int d_;
    std::function<double(const double*, std::uint32_t)> f_;
    std::uint32_t seed_ = 0;
};

TEST(Multires, IdentityWithoutLevelsAndLinearWithThem) {
    const MultiresParametrization plain(5, 4, {});
    EXPECT_TRUE(plain.identity());
    EXPECT_EQ(plain.dimension(), 20);
    EXPECT_DOUBLE_EQ(plain.typicalGain(), 1.0);

    const MultiresParametrization p(5, 4, {{2, 3.0}, {3, 0.5}});
    EXPECT_EQ(p.dimension(), 20 + 4 + 9);
    std::vector<double> theta0(20), u(p.dimension(), 0.0), v(p.dimension());
    for (int i = 0; i < 20; ++i) theta0[i] = 0.1 * i;
    EXPECT_EQ(p.apply(theta0, u), theta0);
    // A constant coarse level is a constant offset of weight * value.
    for (int i = 20; i < 24; ++i) u[i] = 2.0;
    for (double t : p.apply(std::vector<double>(20, 0.0), u)) EXPECT_NEAR(t, 6.0, 1e-12);
    // Linearity: P(a + b) = P(a) + P(b).
    for (int i = 0; i < p.dimension(); ++i) {
        u[i] = std::sin(1.3 * i);
        v[i] = std::cos(0.7 * i);
    }
    std::vector<double> w(p.dimension());
    for (int i = 0; i < p.dimension(); ++i) w[i] = u[i] + v[i];
    const std::vector<double> zero(20, 0.0);
    const auto pu = p.apply(zero, u), pv = p.apply(zero, v), pw = p.apply(zero, w);
    for (int i = 0; i < 20; ++i) EXPECT_NEAR(pw[i], pu[i] + pv[i], 1e-12);
}

TEST(Multires, MeanPreservingKeepsTheApertureMeanHeight) {
    const int nx = 9, ny = 7;
    const std::vector<double> w = meanHeightWeights(nx, ny);
    double sum = 0;
    for (double v : w) sum += v;
    EXPECT_NEAR(sum, 1.0, 1e-12);
    const Aperture ap{-10, 30, 0, 20};
    const MeanPreservingParametrization p(
        Surface(ap, nx, ny, {}).grid(),
        std::make_unique<MultiresParametrization>(nx, ny, std::vector<MultiresLevel>{{3, 2.0}}));
    std::vector<double> theta0(nx * ny), u(p.dimension());
    for (int i = 0; i < nx * ny; ++i) theta0[i] = 0.2 * std::sin(0.9 * i);
    for (int i = 0; i < p.dimension(); ++i) u[i] = std::cos(1.7 * i) + 0.5;  // not zero-mean
    const Surface start(ap, nx, ny, theta0), moved(ap, nx, ny, p.apply(theta0, u));
    const Surface flat(ap, nx, ny, {});
    // The mean over the aperture (100 x 100 cell centres, so up to quadrature error) stays.
    EXPECT_NEAR(geometryError(moved, flat, 400).meanOffsetMm,
                geometryError(start, flat, 400).meanOffsetMm, 1e-5);
    EXPECT_GT(geometryError(moved, start).rmsMm, 0.1);  // and the surface did change
}

TEST(Multires, DiagonalScalesFollowTheCurvature) {
    const int d = 5;
    const double curv[d] = {1, 4, 16, 100, 0.25};
    Fn f(d, [&](const double* x, std::uint32_t) {
        double s = 0;
        for (int i = 0; i < d; ++i) s += curv[i] * x[i] * x[i];
        return s;
    });
    const auto s = diagonalScales(f, std::vector<double>(d, 0.3), 1e-2, 1e6);
    // Median curvature 4: s_i = sqrt(4 / curv_i).
    for (int i = 0; i < d; ++i) EXPECT_NEAR(s[i], std::sqrt(4.0 / curv[i]), 1e-6) << i;
    const auto capped = diagonalScales(f, std::vector<double>(d, 0.3), 1e-2, 2.0);
    EXPECT_DOUBLE_EQ(capped[3], 0.5);
    EXPECT_DOUBLE_EQ(capped[4], 2.0);
}

TEST(Spsa, ResamplingAveragesASamplingBiasOut) {
    // The minimum moves with the sample pattern: at the base pattern it sits at 0.3, over
    // fresh patterns it averages to 0. Fitting the base pattern finds 0.3; resampling finds 0.
    auto bias = [](std::uint32_t seed) {
        return seed == 0 ? 0.3 : 0.2 * (hashToUnit(hash32(seed)) - 0.5);
    };
    auto make = [&] {
        return Fn(1, [&](const double* x, std::uint32_t seed) {
            return (x[0] - bias(seed)) * (x[0] - bias(seed));
        });
    };
    SpsaSettings s;
    s.iterations = 20000;
    const SpsaGains gains{0.3, 0.01, 200};
    Fn fixed = make();
    EXPECT_NEAR(SpsaOptimizer(s).run(fixed, {1.0}, gains, {}).finalHeights[0], 0.3, 0.01);
    s.resample = true;
    Fn fresh = make();
    EXPECT_NEAR(SpsaOptimizer(s).run(fresh, {1.0}, gains, {}).finalHeights[0], 0.0, 0.01);
}

TEST(Renderer, ReseededPatternsKeepTheFluxAndTheBasePatternReturns) {
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 30, 8, 100, -60, 300, 64);
    const Surface s = makeInitialSurface(scene.surface);
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    const Image base = r.render(s);
    r.setSampleSeed(12345);
    const Image other = r.render(s);
    EXPECT_NE(other.pixels, base.pixels);
    EXPECT_NEAR(other.sum() / base.sum(), 1.0,
                1e-4);  // a rotated Hammersley set integrates as well
    r.setSampleSeed(0);
    EXPECT_EQ(r.render(s).pixels, base.pixels);
}

}  // namespace
}  // namespace caustic
