// Robust design (robust_fit.h, design.h's RobustConfig): the averaged fit is the mean of the
// perturbed fits with their exact derivatives, one zero perturbation is the nominal fit bit for
// bit, processes sharing the perturbations compute the same bits as one, and a design run on
// it is reproducible, resumable and lowers the expected objective.
#include "caustic/optimize/robust_fit.h"

#include <gtest/gtest.h>

#include <barrier>
#include <cmath>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "caustic/base/error.h"
#include "caustic/design/design.h"
#include "caustic/render/cpu_renderer.h"
#include "test_scenes.h"
#include "test_vectors.h"

namespace caustic {
namespace {

using test::dotProduct;
using test::randomVector;

struct Case {
    Scene scene;
    Surface start;
    Image target;
};

// A small refractor (7 x 7 control points, 32 x 32 pixels) and the caustic of a wavy surface
// as its target.
const Case& refractor() {
    static const Case c = [] {
        Case k;
        k.scene =
            test::flatScene(MaterialType::Refractive, LightType::Point, 30, 7, 120, -60, 45, 32);
        k.scene.material.ior = 1.5;
        k.scene.render.samplesPerPatch = 256;
        k.scene.render.splat = SplatKind::Bilinear;
        k.start = makeInitialSurface(k.scene.surface);
        Surface truth = k.start;
        truth.fitFunction([](double x, double y) {
            return 0.8 * std::sin(0.08 * x + 0.3) * std::cos(0.06 * y - 0.2);
        });
        Scene t = k.scene;
        t.render.samplesPerPatch = 4096;
        t.render.sampler = Sampler::Jittered;
        CpuRenderer r(t, truth.grid(), RenderSettings::fromScene(t.render));
        k.target = r.render(truth);
        return k;
    }();
    return c;
}

std::unique_ptr<CpuRenderer> rendererOf(const Case& c) {
    return std::make_unique<CpuRenderer>(c.scene, c.start.grid(),
                                         RenderSettings::fromScene(c.scene.render), 1);
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}
bool sameBits(double a, double b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

// A point of the problem: the start plus a smooth deformation.
std::vector<double> pointOf(const Case& c, int dimension, unsigned seed) {
    std::vector<double> u = randomVector(dimension, seed);
    for (double& v : u) v *= 0.05;
    (void)c;
    return u;
}

TEST(RobustFit, PerturbationsArePureFunctionsOfSeedSetAndIndex) {
    const SurfaceGrid g = refractor().start.grid();
    const std::size_t n = std::size_t(g.parameterCount());
    for (ErrorModelKind kind :
         {ErrorModelKind::Uniform, ErrorModelKind::Gaussian, ErrorModelKind::Correlated}) {
        const ErrorModel m{kind, 12};
        const std::vector<double> eight = drawPerturbations(g, m, 0.02, 5, 3, 8);
        const std::vector<double> four = drawPerturbations(g, m, 0.02, 5, 3, 4);
        // Perturbation k does not depend on how many are drawn, nor on the call.
        EXPECT_TRUE(sameBits(std::vector<double>(eight.begin(), eight.begin() + 4 * n), four));
        EXPECT_TRUE(sameBits(drawPerturbations(g, m, 0.02, 5, 3, 8), eight));
        // Another set, another seed: other fields; the precision scales the same fields.
        EXPECT_NE(drawPerturbations(g, m, 0.02, 5, 4, 8), eight);
        EXPECT_NE(drawPerturbations(g, m, 0.02, 6, 3, 8), eight);
        const std::vector<double> twice = drawPerturbations(g, m, 0.04, 5, 3, 8);
        for (std::size_t i = 0; i < eight.size(); ++i) EXPECT_EQ(twice[i], 2 * eight[i]);
        for (double v : drawPerturbations(g, m, 0.0, 5, 3, 2)) EXPECT_EQ(v, 0.0);
        // Antithetic pairs: 2j + 1 is minus 2j, and the pairs differ.
        for (std::size_t i = 0; i < n; ++i) {
            EXPECT_EQ(eight[n + i], -eight[i]);
            EXPECT_EQ(eight[3 * n + i], -eight[2 * n + i]);
        }
        EXPECT_NE(std::vector<double>(eight.begin(), eight.begin() + n),
                  std::vector<double>(eight.begin() + 2 * n, eight.begin() + 3 * n));
        // Never a tolerance study's trial of the same seed (its fields are the test's).
        const ErrorFieldSampler study(g, m, 5);
        std::vector<double> trial(n);
        for (int t = 0; t < 8; ++t) {
            study.unitField(std::uint64_t(3) * kMaxPerturbations + t, trial.data());
            for (double& v : trial) v *= 0.02;
            for (int k = 0; k < 8; k += 2)
                EXPECT_NE(trial,
                          std::vector<double>(eight.begin() + k * n, eight.begin() + (k + 1) * n));
        }
    }
    // The uniform model's bound holds.
    for (double v : drawPerturbations(g, ErrorModel{}, 0.02, 0, 1, 16)) {
        EXPECT_GE(v, -0.02);
        EXPECT_LT(v, 0.02);
    }
}

TEST(RobustFit, OneZeroPerturbationIsTheNominalFitBitForBit) {
    const Case& c = refractor();
    auto r = rendererOf(c);
    ImageFit fit(*r, c.target, 1.5);
    const int nx = c.start.nx();
    auto subspace = std::make_shared<CoarseSubspace>(nx, nx, 5, 5);
    const std::vector<double> h0 = test::wavy(c.scene, 0.2, 3).heightsMm();
    FitProblem nominal(fit, h0, subspace);
    const std::vector<double> zero = drawPerturbations(c.start.grid(), ErrorModel{}, 0.0, 1, 1, 1);
    RobustFitProblem robust(fit, h0, zero, 1, subspace);
    ASSERT_EQ(robust.dimension(), nominal.dimension());
    ASSERT_EQ(robust.residualCount(), nominal.residualCount());
    const int p = nominal.dimension();
    const std::int64_t m = nominal.residualCount();
    const std::vector<double> u = pointOf(c, p, 11), v = randomVector(p, 12);
    std::vector<double> r1(m), r2(m), jv1(m), jv2(m), g1(p), g2(p);
    EXPECT_TRUE(
        sameBits(nominal.residual(u.data(), r1.data()), robust.residual(u.data(), r2.data())));
    EXPECT_TRUE(sameBits(r1, r2));
    nominal.jacobianVector(u.data(), v.data(), jv1.data());
    robust.jacobianVector(u.data(), v.data(), jv2.data());
    EXPECT_TRUE(sameBits(jv1, jv2));
    nominal.jacobianTransposeVector(u.data(), r1.data(), g1.data());
    robust.jacobianTransposeVector(u.data(), r1.data(), g2.data());
    EXPECT_TRUE(sameBits(g1, g2));
    EXPECT_TRUE(sameBits(nominal.heights(u.data()), robust.heights(u.data())));
    double f1[2], f2[2];
    std::vector<double> two = u;
    two.insert(two.end(), v.begin(), v.end());
    nominal.values(two.data(), 2, f1);
    robust.values(two.data(), 2, f2);
    EXPECT_TRUE(sameBits(f1[0], f2[0]) && sameBits(f1[1], f2[1]));
}

TEST(RobustFit, IsTheMeanOfThePerturbedFitsWithTheirDerivatives) {
    const Case& c = refractor();
    auto renderer = rendererOf(c);
    ImageFit fit(*renderer, c.target, 1.0);
    const int k = 3;
    const std::vector<double> h0 = test::wavy(c.scene, 0.2, 4).heightsMm();
    const std::size_t n = h0.size();
    const std::vector<double> d =
        drawPerturbations(c.start.grid(), ErrorModel{ErrorModelKind::Gaussian, 10}, 0.1, 2, 1, k);
    RobustFitProblem robust(fit, h0, d, k);
    const int p = robust.dimension();
    const std::int64_t m = fit.residualCount();
    ASSERT_EQ(robust.residualCount(), k * m);
    const std::vector<double> u = pointOf(c, p, 21), v = randomVector(p, 22);
    std::vector<double> r(k * m), jv(k * m), g(p);
    const double f = robust.residual(u.data(), r.data());
    // Each block is the fit at h(u) + delta_k; f their mean.
    double mean = 0;
    for (int j = 0; j < k; ++j) {
        std::vector<double> hk(n), rk(m);
        for (std::size_t i = 0; i < n; ++i) hk[i] = h0[i] + u[i] + d[j * n + i];
        mean += fit.value(hk.data(), rk.data()) / k;
        EXPECT_TRUE(sameBits(rk, std::vector<double>(r.begin() + j * m, r.begin() + (j + 1) * m)));
    }
    EXPECT_NEAR(f, mean, 1e-14 * mean);
    // The perturbations matter: the nominal fit differs.
    std::vector<double> hu(n);
    for (std::size_t i = 0; i < n; ++i) hu[i] = h0[i] + u[i];
    EXPECT_GT(std::fabs(fit.value(hu.data()) - f), 1e-3 * f);

    // J^T is the adjoint of J on the stacked residual.
    const std::vector<double> w = randomVector(int(k * m), 23);
    robust.jacobianVector(u.data(), v.data(), jv.data());
    robust.jacobianTransposeVector(u.data(), w.data(), g.data());
    double terms = 0;
    for (std::int64_t i = 0; i < k * m; ++i) terms += std::fabs(jv[i] * w[i]);
    EXPECT_NEAR(dotProduct(jv, w), dotProduct(v, g), 1e-6 * terms);

    // The gradient 2/(K m) J^T r is the mean of the perturbed fits' gradients (each checked
    // against finite differences of a double-precision caustic in derivative_test.cpp) ...
    robust.valueAndGradient(u.data(), g.data());
    std::vector<double> meanGradient(p, 0.0), gk(p);
    for (int j = 0; j < k; ++j) {
        std::vector<double> hk(n);
        for (std::size_t i = 0; i < n; ++i) hk[i] = h0[i] + d[j * n + i];
        FitProblem one(fit, hk);
        one.valueAndGradient(u.data(), gk.data());
        for (int i = 0; i < p; ++i) meanGradient[i] += gk[i] / k;
    }
    double scale = 0;
    for (double x : meanGradient) scale = std::max(scale, std::fabs(x));
    for (int i = 0; i < p; ++i) EXPECT_NEAR(g[i], meanGradient[i], 1e-12 * scale) << i;
    // ... and matches central differences of the mean along v. The render is in float and the
    // bilinear splat has kinks: a step of 1e-3 mm, agreement to 3%.
    const double hStep = 1e-3;
    std::vector<double> a = u, b = u;
    for (int i = 0; i < p; ++i) {
        a[i] += hStep * v[i];
        b[i] -= hStep * v[i];
    }
    const double fd =
        (robust.residual(a.data(), nullptr) - robust.residual(b.data(), nullptr)) / (2 * hStep);
    EXPECT_NEAR(dotProduct(g, v), fd, 3e-2 * std::fabs(fd));
    // The nominal gradient is another (the test would pass were the perturbations ignored by
    // the derivatives but not by the values, otherwise).
    FitProblem nominal(fit, h0);
    std::vector<double> gn(p);
    nominal.valueAndGradient(u.data(), gn.data());
    EXPECT_GT(std::fabs(dotProduct(gn, v) - fd), 0.2 * std::fabs(fd))
        << "nominal " << dotProduct(gn, v) << ", robust " << dotProduct(g, v) << ", fd " << fd;
}

// `processes` threads, each its own renderer and fit, sharing K perturbations through an
// in-memory gather (what MPI's Allgatherv does between processes).
class ThreadRanks {
  public:
    explicit ThreadRanks(int processes) : sync_(processes), slots_(processes) {}
    PerturbationRanks ranks(int rank) {
        PerturbationRanks r;
        r.rank = rank;
        r.size = static_cast<int>(slots_.size());
        r.gather = [this, rank](const std::vector<double>& mine, std::vector<double>* all) {
            slots_[rank] = mine;
            sync_.arrive_and_wait();
            all->clear();
            for (const auto& s : slots_) all->insert(all->end(), s.begin(), s.end());
            sync_.arrive_and_wait();
        };
        return r;
    }

  private:
    std::barrier<> sync_;
    std::vector<std::vector<double>> slots_;
};

// What one process computes: a residual, J v, J^T w, values and the scoring objective.
std::vector<double> sharedCalls(const Case& c, const PerturbationRanks& ranks) {
    auto r = rendererOf(c);
    ImageFit fit(*r, c.target, 2.0);
    const int k = 5;
    const std::vector<double> h0 = test::wavy(c.scene, 0.2, 5).heightsMm();
    const std::vector<double> d = drawPerturbations(c.start.grid(), ErrorModel{}, 0.05, 9, 2, k);
    auto subspace = std::make_shared<CoarseSubspace>(7, 7, 5, 5);
    RobustFitProblem robust(fit, h0, d, k, subspace, {}, ranks);
    const int p = robust.dimension();
    const std::vector<double> u = pointOf(c, p, 31), v = randomVector(p, 32);
    std::vector<double> out(robust.residualCount());
    std::vector<double> all;
    all.push_back(robust.residual(u.data(), out.data()));
    all.insert(all.end(), out.begin(), out.end());
    std::vector<double> g(p);
    robust.jacobianTransposeVector(u.data(), out.data(), g.data());
    all.insert(all.end(), g.begin(), g.end());
    robust.jacobianVector(u.data(), v.data(), out.data());
    all.insert(all.end(), out.begin(), out.end());
    // Gauss-Newton's product, fused per perturbation: the two products' bits.
    std::vector<double> split(p), fused(p);
    robust.jacobianTransposeVector(u.data(), out.data(), split.data());
    robust.normalProduct(u.data(), v.data(), fused.data());
    EXPECT_TRUE(sameBits(fused, split));
    all.insert(all.end(), fused.begin(), fused.end());
    double f2[2];
    std::vector<double> two = u;
    two.insert(two.end(), v.begin(), v.end());
    robust.values(two.data(), 2, f2);
    all.insert(all.end(), f2, f2 + 2);
    RobustObjective score(*r, c.target, d, k, ranks);
    all.push_back(score.evaluate(h0));
    all.push_back(double(robust.renders() + robust.derivativePasses() + score.renders()));
    return all;
}

TEST(RobustFit, ProcessesSharingThePerturbationsComputeTheSameBits) {
    const Case& c = refractor();
    const std::vector<double> one = sharedCalls(c, {});
    for (int processes : {2, 3, 5}) {
        ThreadRanks shared(processes);
        std::vector<std::vector<double>> got(processes);
        std::vector<std::thread> threads;
        for (int rank = 0; rank < processes; ++rank)
            threads.emplace_back([&, rank] { got[rank] = sharedCalls(c, shared.ranks(rank)); });
        for (auto& t : threads) t.join();
        for (int rank = 0; rank < processes; ++rank)
            EXPECT_TRUE(sameBits(got[rank], one)) << processes << " processes, rank " << rank;
    }
}

// Short robust designs of the refractor: Gauss-Newton, two stages.
DesignConfig robustConfig(int perturbations, double precisionMm, std::uint64_t seed = 0,
                          int steps = 4) {
    DesignConfig config;
    config.method = OptimizerMethod::GaussNewton;
    config.gradient.stages = {{5, 2.0, steps, 0}, {7, 0.0, steps, 0}};
    config.robust.enabled = true;
    config.robust.perturbations = perturbations;
    config.robust.precisionMm = precisionMm;
    config.robust.seed = seed;
    return config;
}

DesignOutcome design(const DesignConfig& config, const PerturbationRanks& ranks = {},
                     EvaluationTape* tape = nullptr, const OptimizerCallbacks& cb = {}) {
    const Case& c = refractor();
    auto r = rendererOf(c);
    return runDesign(c.scene, c.start, c.target, *r, config, cb, {}, tape, ranks);
}

TEST(RobustDesign, OneZeroPerturbationIsTheNominalDesignBitForBit) {
    DesignConfig nominal = robustConfig(1, 0.0);
    nominal.robust.enabled = false;
    const DesignOutcome a = design(nominal), b = design(robustConfig(1, 0.0));
    EXPECT_TRUE(sameBits(a.result.bestHeights, b.result.bestHeights));
    EXPECT_TRUE(sameBits(a.result.bestMse, b.result.bestMse));
    EXPECT_EQ(a.result.iterations, b.result.iterations);
    EXPECT_TRUE(a.robust.is_null());
    ASSERT_TRUE(b.robust.is_object());
    EXPECT_TRUE(sameBits(b.robust["best"]["nominal_mse"].get<double>(),
                         b.robust["best"]["expected_mse"].get<double>()));
}

TEST(RobustDesign, SameSeedSameSurfaceAndProcessCountChangesNothing) {
    const DesignConfig config = robustConfig(4, 0.05, 7);
    const DesignOutcome a = design(config), b = design(config);
    EXPECT_TRUE(sameBits(a.result.bestHeights, b.result.bestHeights));
    DesignConfig other = config;
    other.robust.seed = 8;
    EXPECT_FALSE(sameBits(design(other).result.bestHeights, a.result.bestHeights));
    for (int processes : {2, 3}) {
        ThreadRanks shared(processes);
        std::vector<DesignOutcome> got(processes);
        std::vector<std::thread> threads;
        for (int rank = 0; rank < processes; ++rank)
            threads.emplace_back([&, rank] { got[rank] = design(config, shared.ranks(rank)); });
        for (auto& t : threads) t.join();
        for (int rank = 0; rank < processes; ++rank) {
            EXPECT_TRUE(sameBits(got[rank].result.bestHeights, a.result.bestHeights))
                << processes << " processes, rank " << rank;
            EXPECT_EQ(got[rank].result.evaluations, a.result.evaluations);
            EXPECT_EQ(got[rank].robust.dump(), a.robust.dump());
        }
    }
}

TEST(RobustDesign, LowersTheExpectedMseOnFieldsItNeverSaw) {
    // The robust design against the nominal one, both judged on 16 fields of another seed:
    // the robust one's mean MSE is lower, and both beat the start. At +-1 mm on the 10 mm
    // pitch (the robust design's expected MSE 3% under the nominal's; at 0.2 mm the two are
    // within 0.3% of each other: there the errors' effect hardly depends on the surface).
    const Case& c = refractor();
    const double precision = 1.0;
    const int steps = 25;
    DesignConfig nominalConfig = robustConfig(1, precision, 0, steps);
    nominalConfig.robust.enabled = false;
    const DesignOutcome nominal = design(nominalConfig);
    const DesignOutcome robust = design(robustConfig(8, precision, 1, steps));
    auto r = rendererOf(c);
    RobustObjective judge(*r, nominal.target,
                          drawPerturbations(c.start.grid(), ErrorModel{}, precision, 1234, 0, 16),
                          16);
    const double start = judge.evaluate(c.start.heightsMm());
    const double n = judge.evaluate(nominal.result.bestHeights);
    const double rb = judge.evaluate(robust.result.bestHeights);
    std::printf("expected MSE on unseen fields: start %.4g, nominal design %.4g, robust %.4g\n",
                start, n, rb);
    std::printf("nominal MSE: nominal design %.4g, robust %.4g\n", nominal.result.bestMse,
                robust.robust["best"]["nominal_mse"].get<double>());
    EXPECT_LT(rb, n);
    EXPECT_LT(n, start);
    // summary.json's record: the expected MSE is the objective's, on the scoring set.
    EXPECT_TRUE(
        sameBits(robust.robust["best"]["expected_mse"].get<double>(), robust.result.bestMse));
    EXPECT_EQ(robust.robust["perturbations"], 8);
    EXPECT_EQ(robust.robust["model"]["type"], "uniform");
}

TEST(RobustDesign, ResumedFromItsTapeEndsAsTheUninterruptedRun) {
    const DesignConfig config = robustConfig(3, 0.05, 2);
    EvaluationTape whole;
    int total = 0;
    OptimizerCallbacks count;
    count.cancelled = [&] { return ++total < 0; };
    const DesignOutcome want = design(config, {}, &whole, count);
    ASSERT_GE(total, 4);
    for (int stopAt : {1, total / 2, total}) {
        EvaluationTape first;
        std::vector<double> kept;
        int polls = 0;
        OptimizerCallbacks cb;
        cb.cancelled = [&] {
            if (++polls < stopAt) return false;
            if (kept.empty()) kept = first.data();
            return true;
        };
        const DesignOutcome stopped = design(config, {}, &first, cb);
        ASSERT_TRUE(stopped.result.cancelled) << stopAt;
        EvaluationTape replay(kept, "checkpoint.bin");
        const DesignOutcome got = design(config, {}, &replay);
        EXPECT_TRUE(sameBits(got.result.bestHeights, want.result.bestHeights)) << stopAt;
        EXPECT_TRUE(sameBits(got.result.bestMse, want.result.bestMse)) << stopAt;
        EXPECT_EQ(got.records.size(), want.records.size()) << stopAt;
        EXPECT_EQ(got.robust.dump(), want.robust.dump()) << stopAt;
    }
}

nlohmann::json sceneWith(const nlohmann::json& optimizer, const nlohmann::json& tolerance) {
    nlohmann::json s = {{"optimizer", optimizer}};
    if (!tolerance.is_null()) s["tolerance"] = tolerance;
    return s;
}

std::string inputError(const nlohmann::json& scene) {
    try {
        parseDesignConfig(scene, "scene.json");
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

TEST(RobustDesign, ReadsTheSceneAndItsToleranceModel) {
    const DesignConfig c = parseDesignConfig(
        sceneWith(
            {{"method", "gauss-newton"}, {"robust", {{"perturbations", 6}, {"seed", 3}}}},
            {{"precision_mm", {0.03, 0.2}}, {"model", "correlated"}, {"correlation_length_mm", 7}}),
        "scene.json");
    EXPECT_TRUE(c.robust.enabled);
    EXPECT_EQ(c.robust.perturbations, 6);
    EXPECT_EQ(c.robust.seed, 3u);
    EXPECT_EQ(c.robust.precisionMm, 0.03);  // the tolerance section's first
    EXPECT_EQ(c.robust.model.kind, ErrorModelKind::Correlated);
    EXPECT_EQ(c.robust.model.correlationLengthMm, 7);
    // Its own precision wins; without a tolerance section, the study's defaults.
    const DesignConfig d =
        parseDesignConfig(sceneWith({{"robust", {{"precision_mm", 0.01}}}}, nullptr), "s.json");
    EXPECT_EQ(d.robust.precisionMm, 0.01);
    EXPECT_EQ(d.robust.perturbations, 8);
    EXPECT_EQ(d.robust.model.kind, ErrorModelKind::Uniform);
    EXPECT_EQ(parseDesignConfig(sceneWith({{"robust", nlohmann::json::object()}}, nullptr), "s")
                  .robust.precisionMm,
              0.02);
    // Written as read: the folder's scene.json designs the same again.
    const nlohmann::json back = designConfigToJson(c);
    const DesignConfig e = parseDesignConfig(sceneWith(back, {{"precision_mm", {0.03, 0.2}},
                                                              {"model", "correlated"},
                                                              {"correlation_length_mm", 7}}),
                                             "scene.json");
    EXPECT_EQ(e.robust.perturbations, 6);
    EXPECT_EQ(e.robust.seed, 3u);
    EXPECT_EQ(e.robust.precisionMm, 0.03);
    EXPECT_FALSE(designConfigToJson(DesignConfig{}).contains("robust"));
}

TEST(RobustDesign, BadSettingsNameTheFileAndKey) {
    const nlohmann::json none = nullptr;
    {
        const std::string e = inputError(sceneWith({{"robust", {{"perturbations", 0}}}}, none));
        EXPECT_NE(e.find("scene.json"), std::string::npos) << e;
        EXPECT_NE(e.find("/optimizer/robust/perturbations"), std::string::npos) << e;
        EXPECT_NE(e.find("1"), std::string::npos) << e;
    }
    EXPECT_NE(inputError(sceneWith({{"robust", {{"samples", 3}}}}, none))
                  .find("/optimizer/robust/samples"),
              std::string::npos);
    EXPECT_NE(inputError(sceneWith({{"robust", 4}}, none)).find("/optimizer/robust"),
              std::string::npos);
    EXPECT_NE(inputError(sceneWith({{"robust", {{"precision_mm", -1}}}}, none))
                  .find("/optimizer/robust/precision_mm"),
              std::string::npos);
    EXPECT_NE(
        inputError(sceneWith({{"method", "hybrid"}, {"robust", nlohmann::json::object()}}, none))
            .find("/optimizer/robust"),
        std::string::npos);
    EXPECT_NE(
        inputError(sceneWith({{"method", "spsa"}, {"robust", nlohmann::json::object()}}, none))
            .find("/optimizer/robust"),
        std::string::npos);
    EXPECT_NE(inputError(sceneWith({{"robust", nlohmann::json::object()}}, {{"model", "wobbly"}}))
                  .find("/tolerance/model"),
              std::string::npos);
    // A scene that auto designs with SPSA (an extended source) is refused when run.
    const Case& c = refractor();
    Scene extended = c.scene;
    extended.light.radiusMm = 2;
    extended.path = "extended.json";
    DesignConfig config;
    config.robust.enabled = true;
    auto r = rendererOf(c);
    try {
        runDesign(extended, c.start, c.target, *r, config, {});
        ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("/optimizer/robust"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("extended.json"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace caustic
