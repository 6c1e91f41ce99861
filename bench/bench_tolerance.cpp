// Google Benchmark target for the tolerance study (docs/benchmarks.md): 200 trials of a
// 64 x 64 control point mirror at 2,048 samples per patch, the paper's E-reflector setting,
// on each backend (the CUDA cases skip without a device). Peer, in the same run: the same 200
// perturbed surfaces rendered through the same renderer alone (in the study's batches), so the
// study's own cost (error fields, metrics, statistics, extra renders) is the difference.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "caustic/base/image_ops.h"
#include "caustic/design/backend.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/error_model.h"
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
    const Surface start = makeInitialSurface(s.surface);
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

// The backend's renderer, or nullptr (and the case skipped) when it cannot run here.
std::unique_ptr<Renderer> rendererFor(benchmark::State& st, const DesignFolder& d, Backend b) {
    if (b == Backend::Cuda && !cudaBackendUsable()) {
        st.SkipWithError(("no CUDA device: " + cudaDeviceDescription()).c_str());
        return nullptr;
    }
    const Scene& s = d.loaded.scene;
    return makeRenderer(s, d.surface.grid(), RenderSettings::fromScene(s.render), b);
}

void BM_ToleranceStudy(benchmark::State& st, Backend backend) {
    const DesignFolder d = eReflectorDesign();
    const auto renderer = rendererFor(st, d, backend);
    if (!renderer) return;
    Renderer& r = *renderer;
    ToleranceOptions o;
    o.precisionsMm = {0.02};
    o.trials = kTrials;
    o.sweepTrials = 0;
    o.sensitivityRegions = 0;
    double renderS = 0, metricsS = 0, relrms = 0;
    for (auto _ : st) {
        const ToleranceResult res = runToleranceStudy(r, d, o);
        benchmark::DoNotOptimize(res.studies.data());
        renderS += res.timing.renderS;
        metricsS += res.timing.metricsS;
        relrms = res.studies[0].summaries[int(Metric::RelRmsNominal)].mean;
    }
    st.counters["relrms_nominal_mean"] = relrms;  // the backends should agree closely
    st.counters["trials_per_s"] =
        benchmark::Counter(double(kTrials) * st.iterations(), benchmark::Counter::kIsRate);
    st.counters["render_s"] = renderS / st.iterations();
    st.counters["errors_metrics_s"] = metricsS / st.iterations();
}

void BM_RenderPeer(benchmark::State& st, Backend backend) {
    const DesignFolder d = eReflectorDesign();
    const auto renderer = rendererFor(st, d, backend);
    if (!renderer) return;
    Renderer& r = *renderer;
    const Scene& s = d.loaded.scene;
    const ErrorFieldSampler sampler(d.surface.grid(), ErrorModel{}, 0);
    const std::size_t nc = d.surface.heightsMm().size();
    std::vector<double> heights(nc * kTrials),
        images(std::size_t(s.receiver.pixelCount()) * kTrials);
    for (int t = 0; t < kTrials; ++t) {
        sampler.unitField(t, heights.data() + t * nc);
        for (std::size_t i = 0; i < nc; ++i)
            heights[t * nc + i] = d.surface.heightsMm()[i] + 0.02 * heights[t * nc + i];
    }
    for (auto _ : st) {
        r.render(heights.data(), kTrials, images.data());  // one batch, as the study does
        benchmark::DoNotOptimize(images.data());
    }
    st.counters["trials_per_s"] =
        benchmark::Counter(double(kTrials) * st.iterations(), benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_ToleranceStudy, e_reflector_200_trials_cpu, Backend::Cpu)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_RenderPeer, e_reflector_200_renders_cpu, Backend::Cpu)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_ToleranceStudy, e_reflector_200_trials_cuda, Backend::Cuda)
    ->Unit(benchmark::kSecond)
    ->Iterations(3)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_RenderPeer, e_reflector_200_renders_cuda, Backend::Cuda)
    ->Unit(benchmark::kSecond)
    ->Iterations(3)
    ->UseRealTime();

}  // namespace
}  // namespace caustic::bench

BENCHMARK_MAIN();
