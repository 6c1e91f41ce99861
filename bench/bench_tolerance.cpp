// Google Benchmark target for the tolerance study (docs/benchmarks.md): 200 trials of a
// 64 x 64 control point mirror at 2,048 samples per patch, the paper's E-reflector setting.
// Peer, in the same run: the same 200 perturbed surfaces rendered through the renderer alone,
// so the study's own cost (error fields, metrics, statistics) is the difference.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "caustic/cpu_renderer.h"
#include "caustic/error_model.h"
#include "caustic/image_ops.h"
#include "caustic/tolerance_study.h"

namespace caustic::bench {
namespace {

constexpr int kTrials = 200;

// samples/e_reflector/scene.json, built in code, with a synthetic design: the parabolic
// start plus smooth bumps, and its own caustic (blurred by 1 pixel) as the target.
DesignFolder eReflectorDesign() {
    DesignFolder d;
    d.folder = "<bench>";
    d.scenePath = "<bench>/scene.json";
    Scene& s = d.loaded.scene;
    s.path = d.scenePath;
    s.light.type = LightType::Point;
    s.light.positionMm = {0, 0, 45};
    s.light.intensityWPerSr = 1000;
    s.surface.aperture = {-60, 60, -60, 60};
    s.surface.nx = s.surface.ny = 64;
    s.surface.init.kind = SurfaceInitKind::Paraboloid;
    s.surface.init.focalLengthMm = 50;
    s.material.type = MaterialType::Reflective;
    s.receiver = {1000, -250, 250, -250, 250, 256, 256};
    s.render.samplesPerPatch = 2048;
    const BSplineSurface start = makeInitialSurface(s.surface);
    d.surface = start;
    const double bx[4] = {-25, 18, 6, -10}, by[4] = {15, 22, -24, -8}, a[4] = {1, -0.7, 0.8, -0.5};
    d.surface.fitFunction([&](double x, double y) {
        double z = start.heightAt(x, y);
        for (int k = 0; k < 4; ++k)
            z += 0.08 * a[k] *
                 std::exp(-((x - bx[k]) * (x - bx[k]) + (y - by[k]) * (y - by[k])) / 450.0);
        return z;
    });
    CpuRenderer r(s, d.surface.grid(), RenderSettings::fromScene(s.render));
    d.target = gaussianBlur(r.render(d.surface), 1.0);
    return d;
}

void BM_ToleranceStudy(benchmark::State& st) {
    const DesignFolder d = eReflectorDesign();
    const Scene& s = d.loaded.scene;
    CpuRenderer r(s, d.surface.grid(), RenderSettings::fromScene(s.render));
    ToleranceOptions o;
    o.precisionsMm = {0.02};
    o.trials = kTrials;
    o.sweepTrials = 0;
    o.sensitivityRegions = 0;
    double renderS = 0, metricsS = 0;
    for (auto _ : st) {
        const ToleranceResult res = runToleranceStudy(r, d, o);
        benchmark::DoNotOptimize(res.studies.data());
        renderS += res.timing.renderS;
        metricsS += res.timing.metricsS;
    }
    st.counters["trials_per_s"] =
        benchmark::Counter(double(kTrials) * st.iterations(), benchmark::Counter::kIsRate);
    st.counters["render_s"] = renderS / st.iterations();
    st.counters["errors_metrics_s"] = metricsS / st.iterations();
}

void BM_RenderPeer(benchmark::State& st) {
    const DesignFolder d = eReflectorDesign();
    const Scene& s = d.loaded.scene;
    CpuRenderer r(s, d.surface.grid(), RenderSettings::fromScene(s.render));
    const ErrorFieldSampler sampler(d.surface.grid(), ErrorModel{}, 0);
    const std::size_t nc = d.surface.heightsMm().size();
    std::vector<double> heights(nc * kTrials), images(s.receiver.pixelCount());
    for (int t = 0; t < kTrials; ++t) {
        sampler.unitField(t, heights.data() + t * nc);
        for (std::size_t i = 0; i < nc; ++i)
            heights[t * nc + i] = d.surface.heightsMm()[i] + 0.02 * heights[t * nc + i];
    }
    for (auto _ : st) {
        for (int t = 0; t < kTrials; ++t) r.render(heights.data() + t * nc, 1, images.data());
        benchmark::DoNotOptimize(images.data());
    }
    st.counters["trials_per_s"] =
        benchmark::Counter(double(kTrials) * st.iterations(), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_ToleranceStudy)
    ->Name("BM_ToleranceStudy/e_reflector/200_trials")
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_RenderPeer)
    ->Name("BM_RenderPeer/e_reflector/200_renders")
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
}  // namespace caustic::bench

BENCHMARK_MAIN();
