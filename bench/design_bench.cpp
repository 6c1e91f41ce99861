// Design time against size (docs/benchmarks.md, "Design time against size"): one generated
// letter scene designed with the defaults (`caustic design`'s, no optimizer section) at a
// control grid and a receiver resolution, on one backend, and what it cost:
//
//   caustic_design_bench --grid N --receiver R [--backend cpu|cuda|auto] [--threads T]
//       [--json FILE]
//
// The scene is the acceptance suite's letter (bench/design_suite/acceptance.py) built in code,
// so that it needs no image file: a 120 x 120 mm mirror of N x N control points, starting as
// the paraboloid whose focus (50 mm) holds a point light of 1000 W/sr, a wall 1.5 m away with
// R x R pixels, and an E of three bars and a stem in the middle 55% of the wall (anti-aliased
// by 4 x 4 supersampling). One run per process, so that the peak resident memory
// (getrusage) is this design's; the GPU's memory in use is sampled at every step.
//
// Prints one line and, with --json, writes total seconds, each stage's grid, blur, residual
// count, derivative passes and seconds (and their split), the peak memories and the final
// relative RMS (blurred 1.5 px, 2 x 2 binned: summary.json's blurred_1_5px).
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "caustic/base/error.h"
#include "caustic/base/file_util.h"
#include "caustic/base/image_ops.h"
#include "caustic/design/backend.h"
#include "caustic/design/design.h"
#include "caustic/scene/scene_io.h"

#if CAUSTIC_DESIGN_BENCH_CUDA
#include <cuda_runtime.h>
#endif

namespace {

using namespace caustic;
using nlohmann::json;

// The letter E in [0, 1]: three bars and a stem inside the middle 55% of an r x r image.
Image letterE(int r) {
    Image img(r, r);
    const auto inside = [](double x, double y) {  // x, y in [0, 1], y down
        const double x0 = 0.29, x1 = 0.71, y0 = 0.225, y1 = 0.775, bar = 0.11;
        if (x < x0 || x > x1 || y < y0 || y > y1) return false;
        if (x < x0 + bar) return true;                          // the stem
        if (y < y0 + bar || y > y1 - bar) return true;          // top, bottom
        return std::abs(y - 0.5) < 0.5 * bar && x < x1 - 0.06;  // the middle
    };
    const int ss = 4;
    for (int y = 0; y < r; ++y)
        for (int x = 0; x < r; ++x) {
            int hits = 0;
            for (int j = 0; j < ss; ++j)
                for (int i = 0; i < ss; ++i)
                    hits += inside((x + (i + 0.5) / ss) / r, (y + (j + 0.5) / ss) / r);
            img.at(x, y) = double(hits) / (ss * ss);
        }
    return img;
}

json letterScene(int grid, int receiver) {
    // The paraboloid sends the focus's light straight up: it lands over the aperture, and the
    // wall spans it with a 2% margin.
    return {{"version", 1},
            {"units", "mm"},
            {"name", "design bench: letter"},
            {"light", {{"type", "point"}, {"position", {0, 0, 50}}, {"intensity", 1000}}},
            {"material", {{"type", "reflective"}, {"reflectance", 1.0}}},
            {"surface",
             {{"type", "bspline"},
              {"aperture", {{"x", {-60, 60}}, {"y", {-60, 60}}}},
              {"control_points", {grid, grid}},
              {"init", {{"type", "paraboloid"}, {"vertex_z", 0}, {"focal_length", 50.0}}}}},
            {"receiver",
             {{"z", 1500.0},
              {"x", {-61.2, 61.2}},
              {"y", {-61.2, 61.2}},
              {"resolution", {receiver, receiver}}}},
            {"render", {{"samples_per_patch", 256}, {"splat", "bilinear"}}}};
}

// Bytes of the GPU's memory in use now (every allocation and the context), -1 without one.
long long gpuMemoryInUseBytes() {
#if CAUSTIC_DESIGN_BENCH_CUDA
    std::size_t freeBytes = 0, totalBytes = 0;
    if (cudaMemGetInfo(&freeBytes, &totalBytes) == cudaSuccess)
        return static_cast<long long>(totalBytes - freeBytes);
    cudaGetLastError();
#endif
    return -1;
}

double peakResidentMiB() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_maxrss) / 1024.0;  // KiB on Linux
}

struct Args {
    int grid = 64, receiver = 256, threads = 0;
    std::string backend = "auto", json;
};

int run(const Args& a) {
    if (!a.json.empty()) checkWritable(a.json);
    const json raw = letterScene(a.grid, a.receiver);
    const LoadedScene loaded = parseScene(raw, "design-bench.json");
    const Scene& scene = loaded.scene;
    const Surface start = initialSurface(scene);
    const DesignConfig config = parseDesignConfig(raw, "design-bench.json");
    const Backend backend = resolveBackend(parseBackend(a.backend));
    BackendOptions bo;
    bo.cpuThreads = a.threads;
    const Image target = letterE(a.receiver);

    long long peakGpu = gpuMemoryInUseBytes();
    auto renderer =
        makeRenderer(scene, start.grid(), RenderSettings::fromScene(scene.render), backend, bo);
    OptimizerCallbacks cb;
    cb.progress = [&](const ProgressRecord&, const std::vector<double>&) {
        peakGpu = std::max(peakGpu, gpuMemoryInUseBytes());
    };
    const RendererFactory factory = [&](const RenderSettings& rs) {
        return makeRenderer(scene, start.grid(), rs, backend, bo);
    };
    const DesignOutcome o = runDesign(scene, start, target, *renderer, config, cb, factory);

    Image caustic(scene.receiver.width, scene.receiver.height);
    renderer->render(o.best.heightsMm().data(), 1, caustic.pixels.data());
    const double relrms = relativeRmsDifference(caustic, o.target, 1.5);
    json stages = json::array();
    std::int64_t passes = 0;
    for (const json& st : o.method.value("stages", json::array())) {
        passes += st.value("derivative_passes", std::int64_t(0));
        stages.push_back(st);
    }
    const json out = {
        {"grid", a.grid},
        {"receiver", a.receiver},
        {"backend", renderer->name()},
        {"device", backend == Backend::Cuda ? cudaDeviceDescription() : std::string("cpu")},
        {"method", methodName(o.methodUsed)},
        {"seconds", o.result.seconds},
        {"derivative_passes", passes},
        {"evaluations", o.result.evaluations},
        {"peak_resident_mib", peakResidentMiB()},
        {"peak_gpu_memory_mib", peakGpu >= 0 ? json(double(peakGpu) / (1 << 20)) : json(nullptr)},
        {"initial_mse", o.initialMse},
        {"best_mse", o.result.bestMse},
        {"relative_rms_blurred_1_5px", relrms},
        {"stages", stages}};
    std::printf(
        "grid %d receiver %d %s: %.2f s, %lld derivative passes, relrms %.4f, peak RSS "
        "%.0f MiB, GPU %s MiB; stages:",
        a.grid, a.receiver, renderer->name().c_str(), o.result.seconds,
        static_cast<long long>(passes), relrms, peakResidentMiB(),
        peakGpu >= 0 ? std::to_string(peakGpu >> 20).c_str() : "-");
    for (const json& st : stages)
        std::printf(" %s@%g:%.2f", st["grid"].dump().c_str(), st.value("blur_px", 0.0),
                    st.value("seconds", 0.0));
    std::printf("\n");
    if (!a.json.empty()) writeFileAtomic(a.json, out.dump(1) + "\n");
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"design a generated letter scene at one size and say what it cost"};
    Args a;
    app.add_option("--grid", a.grid, "control points per axis")->check(CLI::Range(8, 1024));
    app.add_option("--receiver", a.receiver, "receiver pixels per axis")
        ->check(CLI::Range(16, 8192));
    app.add_option("--backend", a.backend, "cpu, cuda or auto");
    app.add_option("--threads", a.threads, "CPU threads (0: all cores)");
    app.add_option("--json", a.json, "write the figures here");
    CLI11_PARSE(app, argc, argv);
    try {
        return run(a);
    } catch (const caustic::InputError& e) {
        std::fprintf(stderr, "caustic_design_bench: error: %s\n", e.what());
        return 2;
    }
}
