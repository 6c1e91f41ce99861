// caustic_speed_accuracy: the speed/accuracy trade of docs/speed-accuracy.md, as JSON lines.
//
//   caustic_speed_accuracy render SCENE SURFACE [--samples 64,256,...] [--samplers hammersley,...]
//       [--accumulation double,float] [--resolutions 64,128,256] [--reference-samples 1048576]
//       [--splat nearest|bilinear] [--seeds 4] [--batch 1] [--backend cpu|cuda] [--min-time S]
//   Each line: the render error of one setting (relative L2 of the irradiance against the
//   reference: the same surface at --reference-samples Hammersley samples per patch, double
//   accumulation, CPU; RMS over --seeds re-randomised patterns) and its time per evaluation.
//
//   caustic_speed_accuracy physics SCENE [SURFACE] [--samples N] [--min-time S]
//   Seconds per CPU evaluation with each optional physics effect alone, all, and none.
//
//   caustic_speed_accuracy design SCENE --target-surface TRUTH | --target IMAGE
//       [--samples N] [--splat S] [--sampler S] [--iterations N] [--backend cpu|cuda]
//   One line: a design run (runDesign, the scene's optimizer settings) and its final quality:
//   the geometry error against TRUTH (the target is then TRUTH's caustic at 262,144 jittered
//   samples per patch) and the relative RMS of the final caustic against the target, rendered
//   at the reference samples; wall time of the run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "caustic/base/error.h"
#include "caustic/design/backend.h"
#include "caustic/design/design.h"
#include "caustic/optimize/objective.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/geometry_error.h"
#include "caustic/scene/scene_io.h"
#if CAUSTIC_SPEED_ACCURACY_IMAGEIO
#include "caustic/target_io.h"
#endif

namespace caustic {
namespace {

using Clock = std::chrono::steady_clock;

std::vector<std::string> split(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ',')) out.push_back(item);
    return out;
}

std::vector<int> splitInts(const std::string& s) {
    std::vector<int> out;
    for (const std::string& t : split(s)) out.push_back(std::atoi(t.c_str()));
    return out;
}

Sampler samplerFromName(const std::string& s) {
    if (s == "random") return Sampler::Random;
    if (s == "jittered") return Sampler::Jittered;
    return Sampler::Hammersley;
}

RenderSettings settingsFor(int samples, Sampler sampler, SplatKind splat, Accumulation acc) {
    RenderSettings rs;
    rs.sampler = makeSamplerParams(sampler, samples, 0);
    rs.samplesPerPatch = rs.sampler.samplesPerPatch;
    rs.splat = splat;
    rs.accumulation = acc;
    return rs;
}

double relativeL2(const std::vector<double>& a, const std::vector<double>& b) {
    double num = 0, den = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        num += (a[i] - b[i]) * (a[i] - b[i]);
        den += b[i] * b[i];
    }
    return den > 0 ? std::sqrt(num / den) : 0.0;
}

double secondsPerEvaluation(Renderer& r, const std::vector<double>& heights, int batch,
                            const std::vector<double>& target, double minSeconds) {
    std::vector<double> h;
    for (int b = 0; b < batch; ++b) h.insert(h.end(), heights.begin(), heights.end());
    std::vector<double> mse(batch);
    r.mse(h.data(), batch, target.data(), mse.data());  // warm-up
    std::vector<double> times;
    double total = 0;
    while (times.size() < 3 || total < minSeconds) {
        const auto t0 = Clock::now();
        r.mse(h.data(), batch, target.data(), mse.data());
        const double t = std::chrono::duration<double>(Clock::now() - t0).count();
        times.push_back(t);
        total += t;
    }
    std::sort(times.begin(), times.end());
    return times[times.size() / 2] / batch;
}

Scene withResolution(Scene s, int res) {
    if (res > 0) {
        const double aspect =
            (s.receiver.y1Mm - s.receiver.y0Mm) / (s.receiver.x1Mm - s.receiver.x0Mm);
        s.receiver.width = res;
        s.receiver.height = std::max(1, static_cast<int>(std::lround(res * aspect)));
    }
    return s;
}

struct Args {
    std::string mode, scene, surface, targetSurface, target, backend = "cpu";
    std::vector<int> samples{64, 256, 1024, 2048, 4096, 8192, 32768};
    std::vector<std::string> samplers{"hammersley", "random", "jittered"};
    std::vector<std::string> accumulations{"double", "float"};
    std::vector<int> resolutions{0};
    int referenceSamples = 1 << 20, seeds = 4, batch = 1, iterations = 0, threads = 0;
    std::string splat = "bilinear", sampler = "hammersley";
    double minSeconds = 0.3;
};

void runRender(const Args& a) {
    const LoadedScene loaded = loadScene(a.scene);
    const Surface s = a.surface.empty() ? initialSurface(loaded.scene) : loadSurface(a.surface);
    const SplatKind splat = a.splat == "nearest" ? SplatKind::Nearest : SplatKind::Bilinear;
    BackendOptions bo;
    bo.cpuThreads = a.threads;
    const Backend backend = resolveBackend(parseBackend(a.backend));
    for (int res : a.resolutions) {
        const Scene scene = withResolution(loaded.scene, res);
        const std::int64_t px = scene.receiver.pixelCount();
        std::vector<double> ref(px);
        const auto t0 = Clock::now();
        {
            // The reference on the fastest backend asked for; CUDA's exact integer sums and the
            // CPU's double sums agree to ~1e-7 (docs/benchmarks.md), far below any error here.
            auto r = makeRenderer(
                scene, s.grid(),
                settingsFor(a.referenceSamples, Sampler::Hammersley, splat, Accumulation::Double),
                backend, bo);
            r->render(s.heightsMm().data(), 1, ref.data());
        }
        const double refSeconds = std::chrono::duration<double>(Clock::now() - t0).count();
        std::fprintf(stderr, "reference %dx%d: %.1f s\n", scene.receiver.width,
                     scene.receiver.height, refSeconds);
        for (const std::string& accName : a.accumulations) {
            const Accumulation acc =
                accName == "float" ? Accumulation::Float : Accumulation::Double;
            if (backend == Backend::Cuda && acc == Accumulation::Float) continue;  // integer sums
            for (const std::string& samplerName : a.samplers) {
                for (int n : a.samples) {
                    const RenderSettings rs =
                        settingsFor(n, samplerFromName(samplerName), splat, acc);
                    auto r = makeRenderer(scene, s.grid(), rs, backend, bo);
                    std::vector<double> img(px);
                    double sq = 0;
                    for (int seed = 0; seed < a.seeds; ++seed) {
                        r->setSampleSeed(static_cast<std::uint32_t>(seed) + 1u);
                        r->render(s.heightsMm().data(), 1, img.data());
                        const double e = relativeL2(img, ref);
                        sq += e * e;
                    }
                    r->setSampleSeed(0);
                    const double sec =
                        secondsPerEvaluation(*r, s.heightsMm(), a.batch, ref, a.minSeconds);
                    nlohmann::json j = {
                        {"mode", "render"},
                        {"scene", a.scene},
                        {"backend", r->name()},
                        {"resolution", {scene.receiver.width, scene.receiver.height}},
                        {"samples_per_patch", rs.samplesPerPatch},
                        {"sampler", samplerName},
                        {"accumulation", backend == Backend::Cuda ? "integer" : accName},
                        {"splat", a.splat},
                        {"batch", a.batch},
                        {"relative_l2", std::sqrt(sq / a.seeds)},
                        {"seconds_per_evaluation", sec},
                        {"samples_per_evaluation", r->samplesPerEvaluation()}};
                    std::printf("%s\n", j.dump().c_str());
                    std::fflush(stdout);
                }
            }
        }
    }
}

void runDesignMode(const Args& a) {
    const LoadedScene loaded = loadScene(a.scene);
    Scene scene = loaded.scene;
    const Surface start = initialSurface(scene);
    const SplatKind splat = a.splat == "nearest" ? SplatKind::Nearest : SplatKind::Bilinear;
    BackendOptions bo;
    bo.cpuThreads = a.threads;
    const Backend backend = resolveBackend(parseBackend(a.backend));
    const std::int64_t px = scene.receiver.pixelCount();

    // The target: a truth surface's caustic, rendered with far more samples and another
    // sampler than any setting measured (no inverse crime), or the scene's image.
    Image relative(scene.receiver.width, scene.receiver.height);
    std::unique_ptr<Surface> truth;
    if (!a.targetSurface.empty()) {
        truth = std::make_unique<Surface>(loadSurface(a.targetSurface));
        auto r = makeRenderer(scene, truth->grid(),
                              settingsFor(262144, Sampler::Jittered, splat, Accumulation::Double),
                              backend, bo);
        r->setSampleSeed(7);
        r->render(truth->heightsMm().data(), 1, relative.pixels.data());
    } else {
#if CAUSTIC_SPEED_ACCURACY_IMAGEIO
        relative = loadTarget(scene).image;
#else
        throw InputError(a.scene, "/target",
                         "expected --target-surface: built without OpenImageIO");
#endif
    }

    DesignConfig config = parseDesignConfig(loaded.raw, a.scene);
    if (a.iterations > 0) {
        config.spsa.iterations = a.iterations;
        config.annealing.iterations = a.iterations;
    }
    const RenderSettings rs =
        settingsFor(a.samples[0], samplerFromName(a.sampler), splat, Accumulation::Double);
    auto renderer = makeRenderer(scene, start.grid(), rs, backend, bo);
    const auto t0 = Clock::now();
    const DesignOutcome out = runDesign(scene, start, relative, *renderer, config, {});
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();

    // Quality, judged at the reference samples whatever the run used.
    auto judge = makeRenderer(
        scene, start.grid(),
        settingsFor(a.referenceSamples, Sampler::Hammersley, splat, Accumulation::Double), backend,
        bo);
    std::vector<double> img(px);
    judge->render(out.best.heightsMm().data(), 1, img.data());
    nlohmann::json j = {{"mode", "design"},
                        {"scene", a.scene},
                        {"backend", renderer->name()},
                        {"samples_per_patch", rs.samplesPerPatch},
                        {"sampler", a.sampler},
                        {"splat", a.splat},
                        {"iterations", out.result.iterations},
                        {"evaluations", out.result.evaluations},
                        {"seconds", wall},
                        {"initial_mse", out.initialMse},
                        {"best_mse", out.result.bestMse},
                        {"relative_rms_to_target", relativeL2(img, out.target.pixels)}};
    if (truth) {
        const GeometryError g = geometryError(out.best, *truth);
        j["geometry_rms_mm"] = g.rmsMm;
        j["geometry_rms_offset_removed_mm"] = g.rmsOffsetRemovedMm;
        const GeometryError g0 = geometryError(start, *truth);
        j["initial_geometry_rms_offset_removed_mm"] = g0.rmsOffsetRemovedMm;
    }
    std::printf("%s\n", j.dump().c_str());
}

// The cost of each optional physics effect (physics.h): seconds per evaluation of the scene as
// it is, with each effect alone, and with all of them, on the CPU renderer.
void runPhysics(const Args& a) {
    const LoadedScene loaded = loadScene(a.scene);
    const Surface s = a.surface.empty() ? initialSurface(loaded.scene) : loadSurface(a.surface);
    const SplatKind splat = a.splat == "nearest" ? SplatKind::Nearest : SplatKind::Bilinear;
    const std::vector<std::string> names{"none",       "fresnel", "absorption",
                                         "dispersion", "radius",  "all"};
    const std::int64_t px = loaded.scene.receiver.pixelCount();
    std::vector<double> zero(px, 0.0);
    for (int rep = 0; rep < 2; ++rep) {  // twice: the spread between passes is the noise
        for (const std::string& f : names) {
            Scene sc = loaded.scene;
            Material& m = sc.material;
            const bool all = f == "all";
            if (all || f == "fresnel") m.fresnel = true;
            if (m.type == MaterialType::Refractive) {
                if (all || f == "absorption") m.absorptionPerMm = 1e-3;
                if (all || f == "dispersion") {
                    m.cauchyBUm2 = 0.0042;
                    m.wavelengthsNm = {450, 550, 650};
                }
            } else if (f == "absorption" || f == "dispersion") {
                continue;
            }
            if (sc.light.type == LightType::Point && (all || f == "radius")) sc.light.radiusMm = 1;
            if (sc.light.type != LightType::Point && f == "radius") continue;
            if (m.fresnel && m.type == MaterialType::Reflective) m.ior = 1.5;
            CpuRenderer r(
                sc, s.grid(),
                settingsFor(a.samples[0], samplerFromName(a.sampler), splat, Accumulation::Double),
                a.threads);
            const double sec = secondsPerEvaluation(r, s.heightsMm(), 1, zero, a.minSeconds);
            nlohmann::json j = {{"mode", "physics"},
                                {"scene", a.scene},
                                {"feature", f},
                                {"pass", rep},
                                {"samples_per_patch", a.samples[0]},
                                {"seconds_per_evaluation", sec}};
            std::printf("%s\n", j.dump().c_str());
            std::fflush(stdout);
        }
    }
}

int run(int argc, char** argv) {
    Args a;
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s render|design SCENE [SURFACE] [options]\n", argv[0]);
        return 2;
    }
    a.mode = argv[1];
    a.scene = argv[2];
    int i = 3;
    if ((a.mode == "render" || a.mode == "physics") && i < argc && argv[i][0] != '-')
        a.surface = argv[i++];
    for (; i < argc; ++i) {
        const std::string k = argv[i];
        if (i + 1 >= argc) {
            std::fprintf(stderr, "missing value for %s\n", k.c_str());
            return 2;
        }
        const std::string v = argv[++i];
        if (k == "--samples")
            a.samples = splitInts(v);
        else if (k == "--samplers")
            a.samplers = split(v);
        else if (k == "--sampler")
            a.sampler = v;
        else if (k == "--accumulation")
            a.accumulations = split(v);
        else if (k == "--resolutions")
            a.resolutions = splitInts(v);
        else if (k == "--reference-samples")
            a.referenceSamples = std::atoi(v.c_str());
        else if (k == "--splat")
            a.splat = v;
        else if (k == "--seeds")
            a.seeds = std::atoi(v.c_str());
        else if (k == "--batch")
            a.batch = std::atoi(v.c_str());
        else if (k == "--backend")
            a.backend = v;
        else if (k == "--min-time")
            a.minSeconds = std::atof(v.c_str());
        else if (k == "--iterations")
            a.iterations = std::atoi(v.c_str());
        else if (k == "--threads")
            a.threads = std::atoi(v.c_str());
        else if (k == "--target-surface")
            a.targetSurface = v;
        else if (k == "--target")
            a.target = v;
        else {
            std::fprintf(stderr, "unknown option %s\n", k.c_str());
            return 2;
        }
    }
    if (a.mode == "render")
        runRender(a);
    else if (a.mode == "physics")
        runPhysics(a);
    else
        runDesignMode(a);
    return 0;
}

}  // namespace
}  // namespace caustic

int main(int argc, char** argv) {
    try {
        return caustic::run(argc, argv);
    } catch (const caustic::InputError& e) {
        std::fprintf(stderr, "caustic_speed_accuracy: error: %s\n", e.what());
        return 2;
    }
}
