#include "caustic/optimize/spsa.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "caustic/optimize/annealing.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/geometry_error.h"
#include "test_scenes.h"

namespace caustic {
namespace {

// A BatchFunction from a lambda.
class Fn final : public BatchFunction {
  public:
    Fn(int d, std::function<double(const double*)> f) : d_(d), f_(std::move(f)) {}
    int dimension() const override { return d_; }

  protected:
    void evaluateBatch(const double* x, int batch, double* out) override {
        for (int b = 0; b < batch; ++b) out[b] = f_(x + std::size_t(b) * d_);
    }

  private:
    int d_;
    std::function<double(const double*)> f_;
};

// The SPSA gradient estimate of iteration k, read off the update with a_k = 1.
std::vector<double> spsaGradient(BatchFunction& f, const std::vector<double>& x, double c,
                                 std::uint32_t seed, int k) {
    const int d = static_cast<int>(x.size());
    std::vector<double> plus(d), minus(d), g(d);
    for (int i = 0; i < d; ++i) {
        plus[i] = spsaProbe(x[i], +1, seed, k, 0, i, c);
        minus[i] = spsaProbe(x[i], -1, seed, k, 0, i, c);
    }
    const double yp = f.evaluate(plus), ym = f.evaluate(minus);
    for (int i = 0; i < d; ++i) g[i] = x[i] - spsaUpdate(x[i], &yp, &ym, 1, seed, k, i, 1.0, c);
    return g;
}

std::vector<double> centralDifference(BatchFunction& f, std::vector<double> x, double h) {
    std::vector<double> g(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
        const double x0 = x[i];
        x[i] = x0 + h;
        const double yp = f.evaluate(x);
        x[i] = x0 - h;
        const double ym = f.evaluate(x);
        x[i] = x0;
        g[i] = (yp - ym) / (2 * h);
    }
    return g;
}

double relativeError(const std::vector<double>& a, const std::vector<double>& b) {
    double num = 0, den = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        num += (a[i] - b[i]) * (a[i] - b[i]);
        den += b[i] * b[i];
    }
    return std::sqrt(num / den);
}

TEST(Spsa, PerturbationsAreRademacherAndIndependent) {
    double mean = 0, corr = 0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
        const float a = spsaSign(7, 3, 0, i), b = spsaSign(7, 4, 0, i);
        ASSERT_TRUE(a == 1.0f || a == -1.0f);
        mean += a;
        corr += a * b;
    }
    EXPECT_LT(std::fabs(mean / n), 0.03);
    EXPECT_LT(std::fabs(corr / n), 0.03);
}

TEST(Spsa, AveragedGradientMatchesCentralDifferences) {
    const int d = 12;
    Fn f(d, [](const double* x) {
        double s = 0, t = 0;
        for (int i = 0; i < d; ++i) {
            s += (i + 1) * std::sin(x[i]);
            t += x[i] * x[i] * (1 + 0.1 * i);
        }
        return s + 0.5 * t + 0.3 * x[0] * x[5];
    });
    std::vector<double> x(d);
    for (int i = 0; i < d; ++i) x[i] = 0.1 * i - 0.4;
    const std::vector<double> ref = centralDifference(f, x, 1e-5);
    std::vector<double> mean(d, 0.0);
    const int m = 40000;
    for (int k = 0; k < m; ++k) {
        const auto g = spsaGradient(f, x, 1e-3, 11, k);
        for (int i = 0; i < d; ++i) mean[i] += g[i] / m;
    }
    // The estimator is unbiased up to O(c^2); its spread falls as sqrt(d / m).
    EXPECT_LT(relativeError(mean, ref), 0.03);
}

TEST(Spsa, AveragedGradientMatchesFiniteDifferencesOfTheCausticObjective) {
    // A smooth caustic objective (bilinear splat) on a 6 x 6 control grid.
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 20, 6, 80, -40, 40, 32);
    scene.render.splat = SplatKind::Bilinear;
    scene.render.samplesPerPatch = 1024;
    Surface truth = makeInitialSurface(scene.surface);
    for (std::size_t i = 0; i < truth.heightsMm().size(); ++i)
        truth.heightsMm()[i] = 0.4 * std::sin(1.7 * double(i));
    CpuRenderer r(scene, truth.grid(), RenderSettings::fromScene(scene.render), 2);
    Objective f(r, r.render(truth));
    std::vector<double> x(truth.heightsMm().size(), 0.0);
    const std::vector<double> ref = centralDifference(f, x, 1e-3);
    std::vector<double> mean(x.size(), 0.0);
    const int m = 6000;
    for (int k = 0; k < m; ++k) {
        const auto g = spsaGradient(f, x, 1e-3, 5, k);
        for (std::size_t i = 0; i < x.size(); ++i) mean[i] += g[i] / m;
    }
    EXPECT_LT(relativeError(mean, ref), 0.15) << "36 unknowns, 6000 directions: expect ~8%";
}

TEST(Spsa, ConvergesOnAQuadratic) {
    const int d = 20;
    Fn f(d, [](const double* x) {
        double s = 0;
        for (int i = 0; i < d; ++i) s += (1 + 0.5 * i) * (x[i] - 0.1 * i) * (x[i] - 0.1 * i);
        return s;
    });
    SpsaSettings s;
    s.iterations = 4000;
    s.seed = 3;
    s.stepMm = 0.1;
    SpsaOptimizer opt(s);
    const std::vector<double> x0(d, 1.0);
    const SpsaCalibration cal = opt.calibrate(f, x0, 1.0);
    const OptimizerResult r = opt.run(f, x0, SpsaGains{cal.a, cal.c, cal.A, s.alpha, s.gamma}, {});
    const double f0 = f.evaluate(x0);
    EXPECT_LT(r.bestMse, 1e-4 * f0);
    for (int i = 0; i < d; ++i) EXPECT_NEAR(r.bestHeights[i], 0.1 * i, 0.02);
}

TEST(Spsa, ConvergesOnRosenbrock) {
    Fn f(2, [](const double* x) {
        return 100 * (x[1] - x[0] * x[0]) * (x[1] - x[0] * x[0]) + (1 - x[0]) * (1 - x[0]);
    });
    SpsaSettings s;
    s.iterations = 60000;
    s.seed = 1;
    SpsaOptimizer opt(s);
    const std::vector<double> x0{-1.2, 1.0};
    const OptimizerResult r = opt.run(f, x0, SpsaGains{0.1, 0.01, 6000, 0.602, 0.101}, {});
    EXPECT_NEAR(r.bestHeights[0], 1.0, 0.03);
    EXPECT_NEAR(r.bestHeights[1], 1.0, 0.06);
    EXPECT_LT(r.bestMse, 1e-3);
}

TEST(Spsa, CalibrationSetsTheFirstStepAndClearsTheNoise) {
    const int d = 50;
    auto quad = [](const double* x) {
        double s = 0;
        for (int i = 0; i < d; ++i) s += (x[i] - 1) * (x[i] - 1);
        return s;
    };
    SpsaSettings s;
    s.iterations = 100;
    s.stepMm = 0.05;
    const std::vector<double> x0(d, 0.0);
    Fn clean(d, quad);
    const SpsaCalibration cal = SpsaOptimizer(s).calibrate(clean, x0, 1.0);
    EXPECT_TRUE(cal.calibratedA && cal.calibratedC);
    EXPECT_DOUBLE_EQ(cal.A, 10.0);  // 10% of the iterations
    EXPECT_LT(cal.noiseStd, 1e-9);  // curvature and rounding only
    // The first step moves every height by a_0 |g0,i|, which calibration sets to stepMm.
    const auto g = spsaGradient(clean, x0, cal.c, s.seed, 0);
    double move = 0;
    for (double v : g) move += std::fabs(SpsaGains{cal.a, cal.c, cal.A}.ak(0) * v) / d;
    EXPECT_NEAR(move, 0.05, 0.02);

    // A noisy objective pushes c up: deterministic jumps on a 1e-7 lattice, like single
    // samples hopping between pixels.
    Fn noisy(d, [&](const double* x) {
        double n = 0;
        for (int i = 0; i < d; ++i)
            n +=
                hashToUnit(hash32(static_cast<std::uint32_t>(std::llround(x[i] * 1e7)) + 977u * i));
        return quad(x) + 0.05 * n;
    });
    const SpsaCalibration cn = SpsaOptimizer(s).calibrate(noisy, x0, 1.0);
    EXPECT_GT(cn.noiseStd, 0.0);
    EXPECT_GT(cn.c, cal.c);
}

TEST(Spsa, SameSeedSameTrajectoryOtherSeedOther) {
    const int d = 8;
    auto make = [] {
        return Fn(d, [](const double* x) {
            double s = 0;
            for (int i = 0; i < d; ++i) s += std::cos(x[i]) + 0.1 * x[i] * x[i];
            return s;
        });
    };
    auto runWith = [&](std::uint32_t seed) {
        Fn f = make();
        SpsaSettings s;
        s.iterations = 300;
        s.seed = seed;
        return SpsaOptimizer(s).run(f, std::vector<double>(d, 0.5), SpsaGains{0.05, 0.01, 30}, {});
    };
    EXPECT_EQ(runWith(4).finalHeights, runWith(4).finalHeights);
    EXPECT_NE(runWith(4).finalHeights, runWith(5).finalHeights);
}

TEST(Spsa, CancelStopsCleanlyAndKeepsTheBest) {
    const int d = 4;
    Fn f(d, [](const double* x) { return x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]; });
    SpsaSettings s;
    s.iterations = 100000;
    int polls = 0;
    OptimizerCallbacks cb;
    cb.cancelled = [&] { return ++polls > 50; };
    const std::vector<double> x0(d, 1.0);
    const OptimizerResult r = SpsaOptimizer(s).run(f, x0, SpsaGains{0.05, 0.01, 10}, cb);
    EXPECT_TRUE(r.cancelled);
    EXPECT_EQ(r.iterations, 50);
    EXPECT_LT(r.bestMse, 4.0);
    EXPECT_DOUBLE_EQ(f.evaluate(r.bestHeights), r.bestMse);  // the kept point is what it claims
}

TEST(Spsa, RestartsWhileAboveTheThreshold) {
    const int d = 3;
    auto make = [] {
        return Fn(d, [](const double* x) { return 1.0 + x[0] * x[0] + x[1] * x[1] + x[2] * x[2]; });
    };
    SpsaSettings s;
    s.iterations = 200;
    s.maxRestarts = 2;
    {
        Fn f = make();
        s.restartMse = 0.5;  // unreachable (the minimum is 1): every restart is used
        const OptimizerResult r =
            SpsaOptimizer(s).run(f, std::vector<double>(d, 2.0), SpsaGains{0.05, 0.01, 20}, {});
        EXPECT_EQ(r.runs, 3);
        EXPECT_EQ(r.iterations, 600);
    }
    {
        Fn f = make();
        s.restartMse = 5.0;  // reached at once
        const OptimizerResult r =
            SpsaOptimizer(s).run(f, std::vector<double>(d, 2.0), SpsaGains{0.05, 0.01, 20}, {});
        EXPECT_EQ(r.runs, 1);
    }
}

TEST(Spsa, BlockingNeverAcceptsAMuchWorseStep) {
    const int d = 6;
    Fn f(d, [](const double* x) {
        double s = 0;
        for (int i = 0; i < d; ++i) s += std::fabs(x[i]) + 0.3 * std::sin(5 * x[i]);
        return s + 3;
    });
    SpsaSettings s;
    s.iterations = 500;
    s.blockingTolerance = 0.01;
    s.reportEvery = 1;
    double last = 1e300;
    bool ok = true;
    OptimizerCallbacks cb;
    cb.progress = [&](const ProgressRecord& r, const std::vector<double>&) {
        if (r.mse > last * 1.01 + 1e-12) ok = false;
        last = r.mse;
    };
    // Large steps: without blocking this walk would often get worse.
    SpsaOptimizer(s).run(f, std::vector<double>(d, 1.0), SpsaGains{0.5, 0.05, 10}, cb);
    EXPECT_TRUE(ok);
}

TEST(Annealing, FindsTheMinimumOfABowlAndIsReproducible) {
    const int d = 4;
    auto make = [] {
        return Fn(d, [](const double* x) {
            double s = 0;
            for (int i = 0; i < d; ++i) s += (x[i] - 0.5) * (x[i] - 0.5);
            return s;
        });
    };
    AnnealingSettings s;
    s.iterations = 20000;
    s.stepMm = 0.2;
    Fn f = make();
    AnnealingOptimizer opt(s);
    const std::vector<double> x0(d, -1.0);
    const AnnealingCalibration cal = opt.calibrate(f, x0, 1.0);
    EXPECT_TRUE(cal.calibratedT0);
    EXPECT_NEAR(std::exp(-cal.meanUphill / cal.t0), s.initialAcceptance, 1e-12);
    const OptimizerResult r = opt.run(f, x0, cal, {});
    EXPECT_LT(r.bestMse, 1e-3);
    Fn g = make();
    const OptimizerResult r2 = AnnealingOptimizer(s).run(g, x0, cal, {});
    EXPECT_EQ(r.bestHeights, r2.bestHeights);
}

}  // namespace
}  // namespace caustic

namespace caustic {
namespace {

TEST(Spsa, GainCheckHalvesAFirstStepThatOvershoots) {
    // A steep valley with a first step asked far too large: the calibrated a would throw every
    // direction across the valley and up the other side; the check halves it until the first
    // step lowers the objective along most calibration directions.
    const int d = 8;
    Fn f(d, [](const double* x) {
        double s = 0;
        for (int i = 0; i < d; ++i) s += 100 * (x[i] - 0.2) * (x[i] - 0.2);
        return s;
    });
    SpsaSettings s;
    s.iterations = 100;
    s.stepMm = 5.0;          // 25 times the distance to the minimum
    s.curvatureCap = false;  // the gain check alone (the cap would stop the overshoot first)
    const std::vector<double> x0(d, 0.0);
    const SpsaCalibration checked = SpsaOptimizer(s).calibrate(f, x0, 1.0);
    s.gainCheck = false;
    const SpsaCalibration unchecked = SpsaOptimizer(s).calibrate(f, x0, 1.0);
    EXPECT_GT(checked.gainHalvings, 0);
    EXPECT_TRUE(checked.gainLowers);
    EXPECT_NEAR(checked.a, unchecked.a * std::pow(0.5, checked.gainHalvings), 1e-12 * unchecked.a);
    EXPECT_EQ(unchecked.gainHalvings, 0);
}

TEST(Spsa, DivergenceGuardReturnsToTheBestAndHalvesTheGain) {
    // A fixed gain far too large for the curvature: without blocking, plain SPSA runs away;
    // the guard sends the run back to its best point with half the gain until it stops doing so.
    const int d = 6;
    Fn f(d, [](const double* x) {
        double s = 0;
        for (int i = 0; i < d; ++i) s += 50 * x[i] * x[i];
        return s;
    });
    SpsaSettings s = SpsaSettings::paperLoop();
    s.iterations = 300;
    s.reportEvery = 5;
    const SpsaGains gains{0.5, 0.01, 10};
    const std::vector<double> x0(d, 0.5);
    const OptimizerResult wild = SpsaOptimizer(s).run(f, x0, gains, {});
    s.divergenceGuard = true;
    const OptimizerResult guarded = SpsaOptimizer(s).run(f, x0, gains, {});
    EXPECT_GT(wild.finalMse, 10 * f.evaluate(x0)) << "the case is meaningful: it diverges";
    EXPECT_GT(guarded.divergenceResets, 0);
    EXPECT_LT(guarded.finalMse, f.evaluate(x0));
}

}  // namespace
}  // namespace caustic

namespace caustic {
namespace {

// The water reconstruction of bench/spsa_bench.cpp, smaller: 12 x 12 control points over
// 100 x 100 mm, ior 1.33, a point light 200 mm above, the floor 100 mm below; the truth two
// long smooth waves; the target its caustic with 8 times the samples and the jittered
// sampler, scaled to the flat start's flux as a design run scales a relative target.
struct WaterCase {
    Scene scene;
    Surface start, truth;
    Image target;
};

WaterCase waterReconstruction() {
    WaterCase w;
    w.scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 200, -100, 75, 64);
    w.scene.light.intensityWPerSr = 1000;
    w.scene.material.ior = 1.33;
    w.scene.render.samplesPerPatch = 512;
    w.scene.render.splat = SplatKind::Bilinear;
    w.start = makeInitialSurface(w.scene.surface);
    w.truth = w.start;
    w.truth.fitFunction([](double x, double y) {
        return 1.6 * std::sin(2 * kPi * x / 140.0 + 0.3) * std::cos(2 * kPi * y / 170.0) +
               0.4 * std::sin(2 * kPi * (x + y) / 120.0);
    });
    Scene t = w.scene;
    t.render.samplesPerPatch = 8 * w.scene.render.samplesPerPatch;
    t.render.sampler = Sampler::Jittered;
    t.render.seed = 99;
    const Image truthImage =
        CpuRenderer(t, w.truth.grid(), RenderSettings::fromScene(t.render)).render(w.truth);
    const double area = w.scene.receiver.pixelAreaMm2();
    CpuRenderer r(w.scene, w.start.grid(), RenderSettings::fromScene(w.scene.render));
    w.target = scaleTargetToFlux(truthImage, r.render(w.start).sum() * area, area);
    return w;
}

TEST(Spsa, CalibratedGainsReconstructWithThePaperLoop) {
    // The loop the device runs (no blocking, no gain check, no divergence guard) with the
    // gains calibrate() gives. Spall's rule alone sets a from the gradient at the flat start;
    // the curvature there is steep for so small a gradient, and those gains diverge (the
    // device bench's run rose tenfold from its start). With the curvature cap the run must
    // make progress in 400 iterations: the MSE below 0.6 of the start's and the geometry error
    // below 0.9 of it (measured: 0.41 and 0.82; plain heights converge slowly, docs/design.md).
    const WaterCase w = waterReconstruction();
    CpuRenderer r(w.scene, w.start.grid(), RenderSettings::fromScene(w.scene.render));
    auto reconstruct = [&](bool cap, SpsaCalibration* cal) {
        Objective f(r, w.target);
        SpsaSettings s = SpsaSettings::paperLoop();
        s.iterations = 400;
        s.curvatureCap = cap;
        SpsaOptimizer opt(s);
        *cal = opt.calibrate(f, w.start.heightsMm(), w.start.grid().hxMm);
        return opt.run(f, w.start.heightsMm(), SpsaGains{cal->a, cal->c, cal->A, s.alpha, s.gamma},
                       {});
    };
    Objective f(r, w.target);
    const double mse0 = f.evaluate(w.start.heightsMm());
    const double geo0 = geometryError(w.start, w.truth).rmsOffsetRemovedMm;
    SpsaCalibration spall, capped;
    const OptimizerResult wild = reconstruct(false, &spall);
    const OptimizerResult run = reconstruct(true, &capped);
    EXPECT_GT(wild.finalMse, mse0) << "the case is meaningful: Spall's gain alone diverges";
    EXPECT_TRUE(capped.curvatureCapped);
    EXPECT_LT(capped.a, spall.a);
    EXPECT_LT(run.finalMse, 0.6 * mse0);
    const double geo =
        geometryError(w.start.withParameters(run.bestHeights), w.truth).rmsOffsetRemovedMm;
    EXPECT_LT(geo, 0.9 * geo0) << "start " << geo0 << " mm";
}

}  // namespace
}  // namespace caustic
