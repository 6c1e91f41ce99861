// A design run interrupted and resumed from its evaluation tape (evaluation_tape.h) ends with
// the uninterrupted run's result bit for bit, for every method, wherever it was interrupted,
// and however often.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "caustic/base/error.h"
#include "caustic/design/design.h"
#include "caustic/optimize/evaluation_tape.h"
#include "caustic/optimize/lbfgs.h"
#include "caustic/render/cpu_renderer.h"
#include "test_scenes.h"

namespace caustic {
namespace {

struct Case {
    Scene scene;
    Surface start;
    Image target;
};

const Case& reconstruction() {
    static const Case c = [] {
        Case k;
        k.scene =
            test::flatScene(MaterialType::Refractive, LightType::Point, 30, 7, 120, -60, 45, 32);
        k.scene.material.ior = 1.33;
        // A bright source: NLopt's L-BFGS takes MSEs of 1e-10 (W/mm^2)^2 for converged.
        k.scene.light.intensityWPerSr *= 1e4;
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

std::vector<DesignStage> shortStages() {
    return {{5, 2.0, 4, 0}, {7, 0.0, 4, 0}};
}

struct TapedRun {
    DesignOutcome outcome;
    std::vector<double> tape;  // what a checkpoint written at the interruption would hold
    bool interrupted = false;
    std::size_t recordsAtStop = 0;  // progress records before the interruption
    int polls = 0;                  // of callbacks.cancelled, after the replay
};

// Runs the design from `tape` (empty: from the start); stopAfter > 0 interrupts it at that
// poll of callbacks.cancelled after the replay, keeping the tape as it stood then.
TapedRun runFrom(const DesignConfig& config, std::vector<double> tape, int stopAfter) {
    const Case& c = reconstruction();
    CpuRenderer renderer(c.scene, c.start.grid(), RenderSettings::fromScene(c.scene.render), 1);
    EvaluationTape t(std::move(tape), "checkpoint.bin");
    TapedRun run;
    int polls = 0;
    std::size_t records = 0;
    OptimizerCallbacks cb;
    cb.progress = [&](const ProgressRecord&, const std::vector<double>&) { ++records; };
    cb.cancelled = [&] {
        if (t.replaying()) return false;
        if (++polls < stopAfter || stopAfter <= 0) return false;
        if (!run.interrupted) {
            run.tape = t.data();
            run.recordsAtStop = records;
        }
        run.interrupted = true;
        return true;
    };
    run.outcome = runDesign(c.scene, c.start, c.target, renderer, config, cb, {}, &t);
    run.polls = polls;
    return run;
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

void expectSameRun(const DesignOutcome& got, const DesignOutcome& want, const std::string& what) {
    EXPECT_TRUE(sameBits(got.result.bestHeights, want.result.bestHeights)) << what;
    EXPECT_TRUE(sameBits(got.result.finalHeights, want.result.finalHeights)) << what;
    EXPECT_EQ(std::memcmp(&got.result.bestMse, &want.result.bestMse, sizeof(double)), 0) << what;
    EXPECT_EQ(got.result.evaluations, want.result.evaluations) << what;
    EXPECT_EQ(got.result.iterations, want.result.iterations) << what;
    EXPECT_EQ(got.result.stopReason, want.result.stopReason) << what;
    ASSERT_EQ(got.records.size(), want.records.size()) << what;
    for (std::size_t i = 0; i < got.records.size(); ++i) {
        const ProgressRecord &g = got.records[i], &w = want.records[i];
        EXPECT_EQ(g.run, w.run) << what << " record " << i;
        EXPECT_EQ(g.iteration, w.iteration) << what << " record " << i;
        EXPECT_EQ(g.evaluations, w.evaluations) << what << " record " << i;
        EXPECT_EQ(std::memcmp(&g.mse, &w.mse, sizeof(double)), 0) << what << " record " << i;
        EXPECT_EQ(std::memcmp(&g.bestMse, &w.bestMse, sizeof(double)), 0)
            << what << " record " << i;
        EXPECT_EQ(std::memcmp(&g.ak, &w.ak, sizeof(double)), 0) << what << " record " << i;
    }
}

// Interrupts the run at its first poll, its last and `between` polls spread between them (one
// interruption, resumed to the end), then at all of them in turn (interrupted, resumed,
// interrupted again, ...): every resumed run ends as the uninterrupted one.
void checkResumes(const DesignConfig& config, int between = 4) {
    const TapedRun whole = runFrom(config, {}, 0);
    ASSERT_FALSE(whole.interrupted);
    ASSERT_GE(whole.polls, between + 2)
        << "too short a run to interrupt: " << whole.outcome.method.dump();
    std::vector<int> points;
    for (int k = 0; k <= between + 1; ++k)
        points.push_back(1 + (whole.polls - 1) * k / (between + 1));
    std::string where;
    for (int p : points) where += " " + std::to_string(p);
    std::printf("%s: %d polls, %zu tape doubles; interrupted at polls%s\n",
                methodName(config.method), whole.polls,
                runFrom(config, {}, whole.polls).tape.size(), where.c_str());
    for (int at : points) {
        const TapedRun first = runFrom(config, {}, at);
        ASSERT_TRUE(first.interrupted) << "the run ended before poll " << at;
        EXPECT_TRUE(first.outcome.result.cancelled);
        const TapedRun resumed = runFrom(config, first.tape, 0);
        EXPECT_FALSE(resumed.interrupted);
        expectSameRun(resumed.outcome, whole.outcome, "interrupted at poll " + std::to_string(at));
        // The replayed records show the seconds the interrupted run recorded.
        ASSERT_LE(first.recordsAtStop, resumed.outcome.records.size());
        for (std::size_t i = 0; i < first.recordsAtStop; ++i)
            EXPECT_EQ(resumed.outcome.records[i].seconds, first.outcome.records[i].seconds)
                << "record " << i;
    }
    // A resumed run's first poll after the replay is the one its tape was taken at.
    std::vector<double> tape;
    int previous = 1;
    for (int at : points) {
        const TapedRun part = runFrom(config, tape, at - previous + 1);
        ASSERT_TRUE(part.interrupted) << "poll " << at;
        tape = part.tape;
        previous = at;
    }
    const TapedRun last = runFrom(config, tape, 0);
    expectSameRun(last.outcome, whole.outcome, "interrupted at every point in turn");
}

TEST(DesignResume, GaussNewtonEndsBitForBit) {
    DesignConfig config;
    config.method = OptimizerMethod::GaussNewton;
    config.gradient.stages = shortStages();
    checkResumes(config);
}

TEST(DesignResume, LbfgsEndsBitForBit) {
    if (!lbfgsAvailable()) GTEST_SKIP() << "built without NLopt";
    DesignConfig config;
    config.method = OptimizerMethod::Lbfgs;
    config.gradient.stages = {{5, 2.0, 8, 0}, {7, 0.0, 8, 0}};
    checkResumes(config);
}

TEST(DesignResume, SpsaEndsBitForBit) {
    DesignConfig config;
    config.method = OptimizerMethod::Spsa;
    config.spsa.iterations = 40;
    config.spsa.reportEvery = 5;
    config.spsa.q = 2;
    checkResumes(config);
}

TEST(DesignResume, SpsaResampledWithRestartsEndsBitForBit) {
    // Resampling changes the renderer's pattern each iteration; restarts start new runs.
    DesignConfig config;
    config.method = OptimizerMethod::Spsa;
    config.spsa.iterations = 20;
    config.spsa.reportEvery = 5;
    config.spsa.resample = true;
    config.spsa.restartMse = 1e-300;  // always above it: every restart is made
    config.spsa.maxRestarts = 2;
    checkResumes(config);
}

TEST(DesignResume, SpsaWithRefreshedPreconditionerEndsBitForBit) {
    // Each refresh of the Gauss-Newton coordinates starts a new SPSA phase from the last one's
    // end; the preconditioner is rendered again on a resume (it is not on the tape).
    DesignConfig config;
    config.method = OptimizerMethod::Spsa;
    config.spsa.iterations = 30;
    config.spsa.reportEvery = 5;
    config.preconditioner.enabled = true;
    config.preconditioner.refreshEvery = 10;
    checkResumes(config);
}

TEST(DesignResume, AnnealingEndsBitForBit) {
    DesignConfig config;
    config.method = OptimizerMethod::Annealing;
    config.annealing.iterations = 150;
    config.annealing.reportEvery = 10;
    checkResumes(config);
}

TEST(DesignResume, HybridEndsBitForBit) {
    // Gauss-Newton, SPSA probes from its result, Gauss-Newton again: interrupted in each.
    DesignConfig config;
    config.method = OptimizerMethod::Hybrid;
    config.gradient.stages = shortStages();
    config.spsa.iterations = 12;
    config.spsa.reportEvery = 4;
    checkResumes(config);
}

TEST(DesignResume, AutoEndsBitForBit) {
    DesignConfig config;  // auto: Gauss-Newton for this differentiable scene
    config.gradient.stages = shortStages();
    checkResumes(config);
}

TEST(DesignResume, AnotherRunsTapeIsRefusedAtItsFirstDifferentCall) {
    DesignConfig config;
    config.method = OptimizerMethod::Spsa;
    config.spsa.iterations = 10;
    TapedRun first = runFrom(config, {}, 5);
    ASSERT_TRUE(first.interrupted);
    config.spsa.seed = 2;  // other perturbations: the tape's keys no longer match
    try {
        runFrom(config, first.tape, 0);
        FAIL() << "a tape of another run was replayed";
    } catch (const InputError& e) {
        EXPECT_EQ(e.file(), "checkpoint.bin");
        EXPECT_EQ(e.pointer(), "/payload");
        EXPECT_NE(std::string(e.what()).find("other inputs"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace caustic
