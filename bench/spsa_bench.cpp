// SPSA on the GPU (docs/benchmarks.md): iterations per second of the device-side loop
// (cuda_spsa.h), of the host loop driving the CUDA renderer and of the host loop driving the
// CPU renderer, on the water configuration; then a water-surface reconstruction end to end.
//
//   caustic_spsa_bench [--truth SURFACE.json] [--iterations N] [--json FILE]
//
// Reconstruction: the target is the caustic of the truth surface (default: two long smooth
// waves built in code) rendered with 8x the samples and the jittered sampler; the objective
// renders 2048 Hammersley samples per patch, bilinear splat; the search starts flat on the
// plain heights, gains calibrated by SpsaOptimizer::calibrate as a design run calibrates them
// (curvature cap, gain check); q = 1; the target scaled to the start's flux as a design run
// scales a relative target. Reported: wall seconds of calibration + loop,
// the MSE reduction and the geometry error against the truth (geometry_error.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench_scenes.h"
#include "caustic/base/file_util.h"
#include "caustic/cuda_device.h"
#include "caustic/cuda_renderer.h"
#include "caustic/cuda_spsa.h"
#include "caustic/optimize/objective.h"
#include "caustic/optimize/spsa.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/geometry_error.h"
#include "caustic/scene/scene_io.h"

namespace caustic::bench {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

Surface smoothWaves(const Scene& scene) {
    Surface s = makeInitialSurface(scene.surface);
    s.fitFunction([](double x, double y) {
        return 1.6 * std::sin(2 * kPi * x / 140.0 + 0.3) * std::cos(2 * kPi * y / 170.0) +
               0.4 * std::sin(2 * kPi * (x + y) / 120.0);
    });
    return s;
}

// The gains a design run's calibration gives (SpsaSettings' defaults: the curvature cap and
// the gain check) for the loop settings s (iterations, q, seed, exponents).
SpsaGains calibrated(BatchFunction& f, const SpsaSettings& s, const Surface& start) {
    SpsaSettings c;
    c.iterations = s.iterations;
    c.q = s.q;
    c.seed = s.seed;
    c.alpha = s.alpha;
    c.gamma = s.gamma;
    const double pitch = std::min(start.grid().hxMm, start.grid().hyMm);
    const SpsaCalibration cal = SpsaOptimizer(c).calibrate(f, start.heightsMm(), pitch);
    return SpsaGains{cal.a, cal.c, cal.A, s.alpha, s.gamma};
}

int main(int argc, char** argv) {
    std::string truthPath, jsonPath;
    int iterations = 2000;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--truth") && i + 1 < argc) truthPath = argv[++i];
        if (!std::strcmp(argv[i], "--json") && i + 1 < argc) jsonPath = argv[++i];
        if (!std::strcmp(argv[i], "--iterations") && i + 1 < argc)
            iterations = std::atoi(argv[++i]);
    }
    if (const CudaDeviceInfo d = queryCudaDevice(0); d.count == 0) {
        std::fprintf(stderr, "caustic_spsa_bench: no CUDA device (%s)\n", d.error.c_str());
        return 2;
    }
    nlohmann::json out;
    Scene scene = waterScene();
    scene.render.splat = SplatKind::Bilinear;
    const RenderSettings rs = RenderSettings::fromScene(scene.render);
    const Surface start = makeInitialSurface(scene.surface);
    const Surface truth = truthPath.empty() ? smoothWaves(scene) : loadSurface(truthPath);
    out["truth"] = truthPath.empty() ? "two smooth waves (built in code)" : truthPath;

    // The target: 8x the samples, jittered, on the GPU.
    Scene targetScene = scene;
    targetScene.render.samplesPerPatch = 8 * scene.render.samplesPerPatch;
    targetScene.render.sampler = Sampler::Jittered;
    targetScene.render.seed = 99;
    Image target(scene.receiver.width, scene.receiver.height);
    {
        CudaRenderer t(targetScene, truth.grid(), RenderSettings::fromScene(targetScene.render));
        t.render(truth.heightsMm().data(), 1, target.pixels.data());
    }
    CudaRenderer gpu(scene, start.grid(), rs);
    {
        // As a design run does (design.h): the target carries the flux the start sends.
        std::vector<double> img(scene.receiver.pixelCount());
        gpu.render(start.heightsMm().data(), 1, img.data());
        double sum = 0;
        for (double v : img) sum += v;
        target = scaleTargetToFlux(target, sum * scene.receiver.pixelAreaMm2(),
                                   scene.receiver.pixelAreaMm2());
    }
    out["device"] = gpu.deviceName();
    std::printf("device: %s\n", gpu.deviceName().c_str());

    // 1. Iteration cost, device-side (no reporting), q = 1 and q = 4.
    for (int q : {1, 4}) {
        SpsaSettings s = SpsaSettings::paperLoop();
        s.q = q;
        s.iterations = 100;
        Objective f(gpu, target);
        const SpsaGains g = calibrated(f, s, start);
        CudaSpsa loop(gpu, target.pixels, s);
        const double sec = loop.timeIterations(start.heightsMm(), g, 100, 1.0);
        out["device_iteration_us"]["q" + std::to_string(q)] = 1e6 * sec;
        std::printf("device loop, q=%d: %.3f us per iteration (%d evaluations + update)\n", q,
                    1e6 * sec, 2 * q);
    }

    // 2. Wall time per iteration of whole runs: device loop (reporting every 10), host loop on
    // the CUDA renderer, host loop on the CPU renderer.
    SpsaSettings s = SpsaSettings::paperLoop();
    s.iterations = 1000;
    s.reportEvery = 10;
    {
        Objective f(gpu, target);
        const SpsaGains g = calibrated(f, s, start);
        CudaSpsa loop(gpu, target.pixels, s);
        auto t0 = Clock::now();
        const OptimizerResult rd = loop.run(start.heightsMm(), g, {});
        const double dev = since(t0) / rd.iterations;
        SpsaSettings sh = s;
        sh.iterations = 300;
        t0 = Clock::now();
        const OptimizerResult rh = SpsaOptimizer(sh).run(f, start.heightsMm(), g, {});
        const double host = since(t0) / rh.iterations;
        out["run_iteration_us"] = {{"device_loop", 1e6 * dev}, {"host_loop_cuda", 1e6 * host}};
        std::printf(
            "whole run, report every 10: device loop %.2f us/iteration, host loop on the "
            "CUDA renderer %.2f us/iteration\n",
            1e6 * dev, 1e6 * host);
    }
    {
        CpuRenderer cpu(scene, start.grid(), rs);
        Objective f(cpu, target);
        SpsaSettings sc = s;
        sc.iterations = 20;
        const SpsaGains g = calibrated(f, sc, start);
        const auto t0 = Clock::now();
        const OptimizerResult rc = SpsaOptimizer(sc).run(f, start.heightsMm(), g, {});
        const double cpuIt = since(t0) / rc.iterations;
        out["run_iteration_us"]["host_loop_cpu"] = 1e6 * cpuIt;
        std::printf("host loop on the CPU renderer (%d threads): %.0f us/iteration\n",
                    cpu.threads(), 1e6 * cpuIt);
    }

    // 3. The reconstruction end to end: calibration + device loop.
    {
        SpsaSettings sr = SpsaSettings::paperLoop();
        sr.iterations = iterations;
        sr.reportEvery = 50;
        const auto t0 = Clock::now();
        Objective f(gpu, target);
        const double mse0 = f.evaluate(start.heightsMm());
        const SpsaGains g = calibrated(f, sr, start);
        const double tCal = since(t0);
        CudaSpsa loop(gpu, target.pixels, sr);
        std::vector<ProgressRecord> records;
        OptimizerCallbacks cb;
        cb.progress = [&](const ProgressRecord& rec, const std::vector<double>&) {
            records.push_back(rec);
        };
        const OptimizerResult r = loop.run(start.heightsMm(), g, cb);
        const double total = since(t0);
        std::printf("reconstruction gains a %.4g c %.4g A %.4g; mse every %d iterations:", g.a, g.c,
                    g.A, 4 * sr.reportEvery);
        for (std::size_t i = 0; i < records.size(); i += 4) std::printf(" %.3g", records[i].mse);
        std::printf("\n");
        const Surface best(start.aperture(), start.nx(), start.ny(), r.bestHeights);
        const GeometryError e0 = geometryError(start, truth), e = geometryError(best, truth);
        out["reconstruction"] = {{"iterations", r.iterations},
                                 {"evaluations", r.evaluations + f.evaluations()},
                                 {"seconds_total", total},
                                 {"seconds_calibration", tCal},
                                 {"initial_mse", mse0},
                                 {"best_mse", r.bestMse},
                                 {"geometry_rms_mm_start", e0.rmsMm},
                                 {"geometry_rms_mm", e.rmsMm},
                                 {"geometry_rms_offset_removed_mm", e.rmsOffsetRemovedMm}};
        std::printf(
            "reconstruction: %d iterations in %.3f s (calibration %.3f s); mse %.4g -> "
            "%.4g (x%.3g); geometry rms %.4f -> %.4f mm (%.4f mm offset removed)\n",
            r.iterations, total, tCal, mse0, r.bestMse, mse0 / r.bestMse, e0.rmsMm, e.rmsMm,
            e.rmsOffsetRemovedMm);
    }
    if (!jsonPath.empty()) writeFileAtomic(jsonPath, out.dump(2) + "\n");
    return 0;
}

}  // namespace
}  // namespace caustic::bench

int main(int argc, char** argv) {
    return caustic::bench::main(argc, argv);
}
