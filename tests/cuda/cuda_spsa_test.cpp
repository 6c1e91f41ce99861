// The device-side SPSA loop against the host loops (spsa.h's SpsaOptimizer). Skips without a
// CUDA device.
#include "caustic/cuda_spsa.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "caustic/cuda_device.h"
#include "caustic/cuda_renderer.h"
#include "caustic/optimize/objective.h"
#include "caustic/optimize/spsa.h"
#include "caustic/render/cpu_renderer.h"
#include "cuda_test_util.h"
#include "test_scenes.h"

namespace caustic {
namespace {

using caustic::test::wavy;

// A water-like refractor whose target is the caustic of a wavy surface; the search starts flat.
struct Problem {
    Scene scene;
    RenderSettings settings;
    Surface truth, start;
    Image target;
};

Problem problem(SplatKind splat, int samples, int resolution) {
    Problem p;
    p.scene = test::flatScene(MaterialType::Refractive, LightType::Point, 50, 8, 200, -100, 75,
                              resolution);
    p.scene.material.ior = 1.33;
    p.scene.render.splat = splat;
    p.scene.render.samplesPerPatch = samples;
    p.settings = RenderSettings::fromScene(p.scene.render);
    p.truth = wavy(p.scene, 1.0, 21);
    p.start = makeInitialSurface(p.scene.surface);
    CpuRenderer cpu(p.scene, p.truth.grid(), p.settings);
    p.target = cpu.render(p.truth);
    return p;
}

SpsaSettings settingsFor(int iterations, int q, int every) {
    SpsaSettings s = SpsaSettings::paperLoop();
    s.iterations = iterations;
    s.q = q;
    s.reportEvery = every;
    s.seed = 7;
    return s;
}

// Gains from the CPU's calibration on the CPU objective: both loops then take identical steps
// for identical objective values.
SpsaGains gainsFor(const Problem& p, const SpsaSettings& s) {
    CpuRenderer cpu(p.scene, p.start.grid(), p.settings);
    Objective f(cpu, p.target);
    SpsaOptimizer opt(s);
    const SpsaCalibration cal = opt.calibrate(f, p.start.heightsMm(), p.start.grid().hxMm);
    return SpsaGains{cal.a, cal.c, cal.A, s.alpha, s.gamma};
}

struct Recorded {
    OptimizerResult result;
    std::vector<ProgressRecord> records;
    std::vector<std::vector<double>> heights;
};

OptimizerCallbacks recorder(Recorded* r) {
    OptimizerCallbacks cb;
    cb.progress = [r](const ProgressRecord& rec, const std::vector<double>& h) {
        r->records.push_back(rec);
        r->heights.push_back(h);
    };
    return cb;
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

void expectDeviceLoopEqualsHostLoop(SplatKind splat, int q, int every, double lo, double hi,
                                    int firstIteration = 0, bool overlapLaunches = true) {
    const Problem p = problem(splat, 256, 64);
    SpsaSettings s = settingsFor(53, q, every);  // 53: the last period is shorter
    s.heightLoMm = lo;
    s.heightHiMm = hi;
    s.restartMse = 1e-30;  // never reached: one restart, whose run uses seed + 1
    s.maxRestarts = 1;
    const SpsaGains g = gainsFor(p, s);
    CudaRendererOptions o;
    o.overlapLaunches = overlapLaunches;
    CudaRenderer gpu(p.scene, p.start.grid(), p.settings, o);
    Recorded host, device;
    {
        Objective f(gpu, p.target);
        host.result =
            SpsaOptimizer(s).run(f, p.start.heightsMm(), g, recorder(&host), firstIteration);
    }
    CudaSpsa loop(gpu, p.target.pixels, s);
    device.result = loop.run(p.start.heightsMm(), g, recorder(&device), firstIteration);

    EXPECT_TRUE(sameBits(device.result.finalHeights, host.result.finalHeights));
    EXPECT_TRUE(sameBits(device.result.bestHeights, host.result.bestHeights));
    EXPECT_EQ(device.result.finalMse, host.result.finalMse);
    EXPECT_EQ(device.result.bestMse, host.result.bestMse);
    EXPECT_EQ(device.result.evaluations, host.result.evaluations);
    EXPECT_EQ(device.result.iterations, host.result.iterations);
    EXPECT_EQ(device.result.runs, 2);
    ASSERT_EQ(device.records.size(), host.records.size());
    for (std::size_t i = 0; i < host.records.size(); ++i) {
        EXPECT_EQ(device.records[i].run, host.records[i].run) << i;
        EXPECT_EQ(device.records[i].iteration, host.records[i].iteration) << i;
        EXPECT_EQ(device.records[i].evaluations, host.records[i].evaluations) << i;
        EXPECT_EQ(device.records[i].mse, host.records[i].mse) << i;
        EXPECT_EQ(device.records[i].bestMse, host.records[i].bestMse) << i;
        EXPECT_EQ(device.records[i].ak, host.records[i].ak) << i;
        EXPECT_TRUE(sameBits(device.heights[i], host.heights[i])) << i;
    }
    // The loop moved: a test of a loop that stands still would prove nothing.
    EXPECT_FALSE(sameBits(host.result.finalHeights, p.start.heightsMm()));
    if (firstIteration == 0) {
        EXPECT_LT(host.result.bestMse, host.records.front().mse);
    }
}

TEST(CudaSpsa, DeviceLoopEqualsHostLoopBitForBit) {
    SKIP_WITHOUT_GPU();
    expectDeviceLoopEqualsHostLoop(SplatKind::Bilinear, 1, 10, 0, 0);
    expectDeviceLoopEqualsHostLoop(SplatKind::Nearest, 3, 7, 0, 0);
    expectDeviceLoopEqualsHostLoop(SplatKind::Bilinear, 2, 1, -0.05, 0.05);  // the box binds
    // A run continued from iteration 13: the first graph runs up to the report at 20.
    expectDeviceLoopEqualsHostLoop(SplatKind::Bilinear, 1, 10, 0, 0, 13);
    // Kernels one after the other (the runs above overlap each with the one before it).
    expectDeviceLoopEqualsHostLoop(SplatKind::Nearest, 1, 10, 0, 0, 0, false);
}

TEST(CudaSpsa, TrajectoryAgreesWithTheCpuLoopOver100Iterations) {
    SKIP_WITHOUT_GPU();
    // Bilinear splat: the objective is continuous in the heights, so the ~1e-8 relative
    // difference between CPU and CUDA images moves the trajectory continuously too.
    const Problem p = problem(SplatKind::Bilinear, 512, 64);
    const SpsaSettings s = settingsFor(100, 1, 10);
    const SpsaGains g = gainsFor(p, s);
    CpuRenderer cpu(p.scene, p.start.grid(), p.settings);
    Objective f(cpu, p.target);
    const OptimizerResult a = SpsaOptimizer(s).run(f, p.start.heightsMm(), g, {});
    CudaRenderer gpu(p.scene, p.start.grid(), p.settings);
    CudaSpsa loop(gpu, p.target.pixels, s);
    const OptimizerResult b = loop.run(p.start.heightsMm(), g, {});
    double moved = 0, apart = 0;
    for (std::size_t i = 0; i < a.finalHeights.size(); ++i) {
        moved = std::max(moved, std::fabs(a.finalHeights[i] - p.start.heightsMm()[i]));
        apart = std::max(apart, std::fabs(a.finalHeights[i] - b.finalHeights[i]));
    }
    std::printf("CPU vs CUDA after 100 iterations: max |dh| %.3e mm, max step sum %.3e mm\n", apart,
                moved);
    EXPECT_GT(moved, 0.0);
    // Images agree to ~3e-7 (the rounding of counts); the gradient estimate divides
    // differences of such images by 2 c_k, so the paths separate slowly (measured on an H100:
    // 1.3e-2 mm of 2.0 mm after 100 iterations, final mse within 1.4e-4).
    EXPECT_LE(apart, 0.02 * moved);
    EXPECT_NEAR(b.finalMse / a.finalMse, 1.0, 1e-3);
}

// A short loop on a small scene, for compute-sanitizer (bench/run_device.sh).
TEST(CudaSpsa, SmallLoopCountsAndMoves) {
    SKIP_WITHOUT_GPU();
    const Problem p = problem(SplatKind::Bilinear, 64, 24);
    const SpsaSettings s = settingsFor(12, 2, 5);
    const SpsaGains g = gainsFor(p, s);
    CudaRenderer gpu(p.scene, p.start.grid(), p.settings);
    CudaSpsa loop(gpu, p.target.pixels, s);
    const OptimizerResult r = loop.run(p.start.heightsMm(), g, {});
    EXPECT_EQ(r.iterations, 12);
    EXPECT_EQ(r.evaluations, 1 + 12 * 4 + 3 + 1);                 // start, probes, 3 reports, end
    EXPECT_FALSE(sameBits(r.finalHeights, p.start.heightsMm()));  // the updates ran
    double finalMse = -1;
    gpu.mse(r.finalHeights.data(), 1, p.target.pixels.data(), &finalMse);
    EXPECT_EQ(finalMse, r.finalMse);
    EXPECT_GT(loop.timeIterations(p.start.heightsMm(), g, 5, 0.0), 0.0);
}

TEST(CudaSpsa, RefusesWhatOnlyTheHostLoopDoes) {
    SpsaSettings s = SpsaSettings::paperLoop();
    EXPECT_TRUE(CudaSpsa::supports(s));
    s.blockingTolerance = 0.01;
    EXPECT_FALSE(CudaSpsa::supports(s));
    s.blockingTolerance = 0;
    s.divergenceGuard = true;
    EXPECT_FALSE(CudaSpsa::supports(s));
    s.divergenceGuard = false;
    s.q = 65;
    EXPECT_FALSE(CudaSpsa::supports(s));
    EXPECT_FALSE(CudaSpsa::supports(SpsaSettings{}));  // the defaults block
}

}  // namespace
}  // namespace caustic
