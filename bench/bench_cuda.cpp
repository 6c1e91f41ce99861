// Google Benchmark cases for the CUDA renderer (docs/benchmarks.md): batched mse of the water
// and reflector configurations at batch sizes 1, 2, 64 and 512, through the host interface
// (BM_CudaMse: heights up, mse down, every call) and device-side (BM_CudaMseDevice: the launch
// sequence as a CUDA graph, timed with events; BM_CudaMseTiles: the same for each tile size
// and window capacity; BM_CudaMseOverlap: with and without overlapped launches), and the device
// SPSA loop's iteration (BM_CudaSpsaIteration). Counters: evals_per_s, samples_per_s.
#include <benchmark/benchmark.h>

#include <vector>

#include "bench_scenes.h"
#include "caustic/cuda_device.h"
#include "caustic/cuda_renderer.h"
#include "caustic/design/backend.h"

namespace caustic::bench {
namespace {

struct Setup {
    Scene scene;
    std::vector<double> heights, target;
};

Setup makeSetup(Scene (*makeScene)(), double amplitude, int batch) {
    Setup s{makeScene(), {}, {}};
    for (int b = 0; b < batch; ++b) {
        const Surface w = wavySurface(s.scene, amplitude, 1000u + static_cast<unsigned>(b));
        s.heights.insert(s.heights.end(), w.heightsMm().begin(), w.heightsMm().end());
    }
    return s;
}

void counters(benchmark::State& st, double evals, double samplesPerEval) {
    st.counters["evals_per_s"] = benchmark::Counter(evals, benchmark::Counter::kIsRate);
    st.counters["samples_per_s"] =
        benchmark::Counter(evals * samplesPerEval, benchmark::Counter::kIsRate);
}

void BM_CudaMse(benchmark::State& st, Scene (*makeScene)(), double amplitude) {
    if (!cudaDeviceAvailable()) {
        st.SkipWithError("no CUDA device");
        return;
    }
    const int batch = static_cast<int>(st.range(0));
    Setup s = makeSetup(makeScene, amplitude, batch);
    const Surface ref = wavySurface(s.scene, amplitude, 7);
    CudaRenderer r(s.scene, ref.grid(), RenderSettings::fromScene(s.scene.render));
    s.target.resize(s.scene.receiver.pixelCount());
    r.render(ref.heightsMm().data(), 1, s.target.data());
    std::vector<double> mse(batch);
    r.mse(s.heights.data(), batch, s.target.data(), mse.data());
    for (auto _ : st) {
        r.mse(s.heights.data(), batch, s.target.data(), mse.data());
        benchmark::DoNotOptimize(mse.data());
    }
    counters(st, double(st.iterations()) * batch, double(r.samplesPerEvaluation()));
}

// `batch` wavy candidates, a renderer with `options` and its target (the caustic of another
// wavy surface); each benchmark iteration's time is seconds(renderer, setup), which covers
// `evaluations` evaluations.
template <class Seconds>
void timeWithRenderer(benchmark::State& st, Scene (*makeScene)(), double amplitude, int batch,
                      const CudaRendererOptions& options, int evaluations, Seconds seconds) {
    if (!cudaDeviceAvailable()) {
        st.SkipWithError("no CUDA device");
        return;
    }
    Setup s = makeSetup(makeScene, amplitude, batch);
    const Surface ref = wavySurface(s.scene, amplitude, 7);
    CudaRenderer r(s.scene, ref.grid(), RenderSettings::fromScene(s.scene.render), options);
    s.target.resize(s.scene.receiver.pixelCount());
    r.render(ref.heightsMm().data(), 1, s.target.data());
    for (auto _ : st) st.SetIterationTime(seconds(r, s));
    counters(st, double(st.iterations()) * evaluations, double(r.samplesPerEvaluation()));
}

// The launch sequence as a CUDA graph, timed with events; `st.range(0)` is the batch.
void timeOnDevice(benchmark::State& st, Scene (*makeScene)(), double amplitude,
                  const CudaRendererOptions& options) {
    const int batch = static_cast<int>(st.range(0));
    timeWithRenderer(st, makeScene, amplitude, batch, options, batch,
                     [batch](CudaRenderer& r, const Setup& s) {
                         return r.timeDeviceMse(s.heights.data(), batch, s.target.data(), 0.05);
                     });
}

void BM_CudaMseDevice(benchmark::State& st, Scene (*makeScene)(), double amplitude) {
    timeOnDevice(st, makeScene, amplitude, {});
}

// The kernel's two tuning knobs (CudaRendererOptions): samples per tile and the shared
// window's capacity in pixels.
void BM_CudaMseTiles(benchmark::State& st, Scene (*makeScene)(), double amplitude) {
    CudaRendererOptions o;
    o.tileSamples = static_cast<int>(st.range(1));
    o.windowPixels = static_cast<int>(st.range(2));
    timeOnDevice(st, makeScene, amplitude, o);
}

// Programmatic dependent launch on and off (CudaRendererOptions::overlapLaunches), with the
// automatic tile: one evaluation per graph replay, where only the finish kernel overlaps.
void BM_CudaMseOverlap(benchmark::State& st, Scene (*makeScene)(), double amplitude) {
    CudaRendererOptions o;
    o.overlapLaunches = st.range(1) != 0;
    timeOnDevice(st, makeScene, amplitude, o);
}

// Microseconds per iteration of the device SPSA loop (q = 1: 2 evaluations and the update; 100
// iterations per graph), for a tile size (0: automatic) with and without overlapped launches,
// where each iteration's trace kernel also overlaps the update before it.
void BM_CudaSpsaIteration(benchmark::State& st, Scene (*makeScene)(), double amplitude) {
    CudaRendererOptions o;
    o.tileSamples = static_cast<int>(st.range(0));
    o.overlapLaunches = st.range(1) != 0;
    timeWithRenderer(st, makeScene, amplitude, 1, o, 2, [](CudaRenderer& r, const Setup& s) {
        return spsaIterationSeconds(r, s.heights, s.target, 1, 100);
    });
}

BENCHMARK_CAPTURE(BM_CudaMse, water, &waterScene, 0.5)
    ->ArgsProduct({{1, 2, 64, 512}})
    ->ArgNames({"batch"})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_CudaMse, reflector, &reflectorScene, 0.05)
    ->ArgsProduct({{1, 2, 64, 512}})
    ->ArgNames({"batch"})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_CudaMseDevice, water, &waterScene, 0.5)
    ->ArgsProduct({{1, 2, 64, 512}})
    ->ArgNames({"batch"})
    ->Unit(benchmark::kMicrosecond)
    ->UseManualTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_CudaMseDevice, reflector, &reflectorScene, 0.05)
    ->ArgsProduct({{1, 2, 64, 512}})
    ->ArgNames({"batch"})
    ->Unit(benchmark::kMicrosecond)
    ->UseManualTime()
    ->Iterations(3);

BENCHMARK_CAPTURE(BM_CudaMseTiles, water, &waterScene, 0.5)
    ->ArgsProduct({{1, 2, 64, 512}, {256, 512, 2048}, {1024, 4096, 8192}})
    ->ArgNames({"batch", "tile", "window"})
    ->Unit(benchmark::kMicrosecond)
    ->UseManualTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_CudaMseOverlap, water, &waterScene, 0.5)
    ->ArgsProduct({{1, 2, 64, 512}, {0, 1}})
    ->ArgNames({"batch", "overlap"})
    ->Unit(benchmark::kMicrosecond)
    ->UseManualTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_CudaSpsaIteration, water, &waterScene, 0.5)
    ->ArgsProduct({{0, 256, 512}, {0, 1}})
    ->ArgNames({"tile", "overlap"})
    ->Unit(benchmark::kMicrosecond)
    ->UseManualTime()
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_CudaMseTiles, reflector, &reflectorScene, 0.05)
    ->ArgsProduct({{2, 512}, {256, 512, 2048}, {1024, 4096, 8192}})
    ->ArgNames({"batch", "tile", "window"})
    ->Unit(benchmark::kMicrosecond)
    ->UseManualTime()
    ->Iterations(3);

}  // namespace
}  // namespace caustic::bench
