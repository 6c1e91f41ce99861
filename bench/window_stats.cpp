// The CUDA trace kernel's shared window, sized on the CPU (docs/benchmarks.md): for each tile
// of the benchmark configurations (water, reflector; 256- and 2048-sample tiles), the pixels
// of the box its splats reach (PixelBox, what the window holds now) and of the pixel-index
// range they reach (whole rows, what it held before 2026-12-17). Same samples, same trace and
// footprints as the renderers; no GPU needed.
//
//   caustic_window_stats
#include <algorithm>
#include <cstdio>
#include <vector>

#include "bench_scenes.h"
#include "caustic/render/renderer.h"
#include "caustic/scene/sampling.h"
#include "caustic/scene/scene.h"
#include "caustic/scene/trace.h"

namespace caustic::bench {
namespace {

template <LightType L, MaterialType M, SplatKind S>
void report(const char* name, const Scene& scene, const Surface& surface) {
    const RenderSettings rs = RenderSettings::fromScene(scene.render);
    const SurfaceGrid& g = surface.grid();
    const TraceParams p = makeTraceParams(scene, g, rs.samplesPerPatch);
    std::vector<float> frame;
    for (double h : surface.heightsMm()) frame.push_back(heightInFrame(p, h));
    for (int tile : {256, 2048}) {
        // The default window capacity for this tile size (CudaRendererOptions::windowPixels).
        const long long capacity = tile == 2048 ? 8192 : 4096;
        double boxSum = 0, rangeSum = 0, tiles = 0, rangesOver = 0;
        long long boxMax = 0, rangeMax = 0;
        for (int pj = 0; pj < g.spansY(); ++pj)
            for (int pi = 0; pi < g.spansX(); ++pi)
                for (int t0 = 0; t0 < rs.samplesPerPatch; t0 += tile) {
                    PixelBox box;
                    long long lo = p.width * static_cast<long long>(p.height), hi = -1;
                    for (int i = t0; i < std::min(t0 + tile, rs.samplesPerPatch); ++i) {
                        const SamplePoint sp = samplePoint(rs.sampler, pj * g.spansX() + pi, i);
                        const Footprint f =
                            footprint<S>(traceSample<L, M>(p, frame.data(), pi, pj, sp.u, sp.v),
                                         p.width, p.height);
                        growPixelBox<S>(box, f, p.width, p.height);
                        splatFootprint<S>(f, p.width, p.height, [&](int idx, float) {
                            lo = std::min<long long>(lo, idx);
                            hi = std::max<long long>(hi, idx);
                        });
                    }
                    if (box.empty()) continue;
                    tiles += 1;
                    rangesOver += hi - lo + 1 > capacity ? 1 : 0;
                    boxSum += box.pixels();
                    rangeSum += static_cast<double>(hi - lo + 1);
                    boxMax = std::max<long long>(boxMax, box.pixels());
                    rangeMax = std::max(rangeMax, hi - lo + 1);
                }
        std::printf(
            "%-9s %4dx%-4d tile %4d: %6.0f tiles reach the receiver; box %5.0f px mean, "
            "%5lld max; index range %5.0f px mean, %5lld max, %4.1f%% over %lld\n",
            name, p.width, p.height, tile, tiles, boxSum / tiles, boxMax, rangeSum / tiles,
            rangeMax, 100.0 * rangesOver / tiles, capacity);
    }
}

void reportScene(const char* name, const Scene& scene, double amplitudeMm) {
    const Surface s = wavySurface(scene, amplitudeMm, 1000u);  // bench_cuda.cpp's first
    withSceneFeatures(
        scene.light.type, scene.material.type, scene.render.splat, [&](auto l, auto m, auto k) {
            report<decltype(l)::value, decltype(m)::value, decltype(k)::value>(name, scene, s);
        });
}

}  // namespace
}  // namespace caustic::bench

int main() {
    using namespace caustic::bench;
    reportScene("water", waterScene(), 0.5);
    reportScene("reflector", reflectorScene(), 0.05);
    return 0;
}
