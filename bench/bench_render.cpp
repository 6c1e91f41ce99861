// Google Benchmark target for the CPU renderer (docs/benchmarks.md). Counters:
// samples_per_s and evals_per_s. The plain peer runs the same physics the plain way.
#include <benchmark/benchmark.h>

#include <cmath>
#include <thread>
#include <vector>

#include "bench_scenes.h"
#include "caustic/optimize/image_fit.h"
#include "caustic/render/cpu_renderer.h"
#include "plain_peer.h"

namespace caustic::bench {
namespace {

void report(benchmark::State& st, double samplesPerEval) {
    st.counters["samples_per_s"] =
        benchmark::Counter(samplesPerEval * st.iterations(), benchmark::Counter::kIsRate);
    st.counters["evals_per_s"] =
        benchmark::Counter(double(st.iterations()), benchmark::Counter::kIsRate);
}

void BM_CpuRender(benchmark::State& st, Scene (*makeScene)(), double amplitude) {
    const Scene scene = makeScene();
    const Surface s = wavySurface(scene, amplitude, 7);
    const int threads = static_cast<int>(st.range(0));
    const int splat = static_cast<int>(st.range(1));
    RenderSettings rs = RenderSettings::fromScene(scene.render);
    rs.splat = splat ? SplatKind::Bilinear : SplatKind::Nearest;
    CpuRenderer r(scene, s.grid(), rs, threads);
    std::vector<double> img(scene.receiver.pixelCount());
    for (auto _ : st) {
        r.renderFlux(s.heightsMm().data(), img.data());
        benchmark::DoNotOptimize(img.data());
    }
    report(st, double(r.samplesPerEvaluation()));
}

void BM_PlainPeer(benchmark::State& st, Scene (*makeScene)(), double amplitude) {
    const Scene scene = makeScene();
    const Surface s = wavySurface(scene, amplitude, 7);
    const int threads = static_cast<int>(st.range(0));
    std::vector<double> img;
    for (auto _ : st) {
        plainRender(scene, s.grid(), s.heightsMm().data(), scene.render.samplesPerPatch, threads,
                    &img);
        benchmark::DoNotOptimize(img.data());
    }
    report(st, double(s.grid().patchCount()) * scene.render.samplesPerPatch);
    // Same work: the plain image and the renderer's agree to float rounding.
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render), threads);
    std::vector<double> ours(scene.receiver.pixelCount());
    r.renderFlux(s.heightsMm().data(), ours.data());
    double num = 0, den = 0;
    for (std::size_t i = 0; i < ours.size(); ++i) {
        num += (ours[i] - img[i]) * (ours[i] - img[i]);
        den += img[i] * img[i];
    }
    st.counters["rel_l2_vs_renderer"] = std::sqrt(num / den);
}

// The derivative passes with the bilinear splat (the derivatives need it), as `caustic bench`
// times them: pass 0 the MSE and its gradient (ImageFit: a render and J^T w), 1 J v, 2 J^T w,
// 3 the bilinear render itself, their yardstick.
void BM_CpuDerivative(benchmark::State& st, Scene (*makeScene)(), double amplitude) {
    Scene scene = makeScene();
    scene.render.splat = SplatKind::Bilinear;
    const Surface ref = wavySurface(scene, amplitude, 7);
    const Surface at = wavySurface(scene, amplitude, 1000u);
    const int threads = static_cast<int>(st.range(0));
    const int pass = static_cast<int>(st.range(1));
    CpuRenderer r(scene, ref.grid(), RenderSettings::fromScene(scene.render), threads);
    Image target(scene.receiver.width, scene.receiver.height);
    r.render(ref.heightsMm().data(), 1, target.pixels.data());
    ImageFit fit(r, target);
    const std::size_t n = at.heightsMm().size();
    std::vector<double> image(target.pixels.size()), grad(n), dir(n, 1e-3);
    const double* h = at.heightsMm().data();
    for (auto _ : st) {
        if (pass == 0)
            benchmark::DoNotOptimize(fit.valueAndGradient(h, grad.data()));
        else if (pass == 1)
            r.jacobianVector(h, dir.data(), image.data());
        else if (pass == 2)
            r.jacobianTransposeVector(h, target.pixels.data(), grad.data());
        else
            r.render(h, 1, image.data());
        benchmark::DoNotOptimize(image.data());
        benchmark::DoNotOptimize(grad.data());
    }
    report(st, double(r.samplesPerEvaluation()));
}

const int kCores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

BENCHMARK_CAPTURE(BM_CpuRender, water, &waterScene, 0.5)
    ->ArgsProduct({{1, kCores}, {0, 1}})
    ->ArgNames({"threads", "bilinear"})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_PlainPeer, water, &waterScene, 0.5)
    ->ArgsProduct({{1, kCores}})
    ->ArgNames({"threads"})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_CpuDerivative, water, &waterScene, 0.5)
    ->ArgsProduct({{1, kCores}, {0, 1, 2, 3}})
    ->ArgNames({"threads", "pass"})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_CpuRender, reflector, &reflectorScene, 0.05)
    ->ArgsProduct({{kCores}, {0, 1}})
    ->ArgNames({"threads", "bilinear"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_PlainPeer, reflector, &reflectorScene, 0.05)
    ->Args({kCores})
    ->ArgNames({"threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_CpuDerivative, reflector, &reflectorScene, 0.05)
    ->ArgsProduct({{kCores}, {0, 1, 2, 3}})
    ->ArgNames({"threads", "pass"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace caustic::bench

BENCHMARK_MAIN();
