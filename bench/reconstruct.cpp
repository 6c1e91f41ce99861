// The water-surface reconstruction of the paper's section 6 without image files: the target
// is rendered here from the known surface (many jittered samples, not the optimizer's
// Hammersley set), then runDesign reconstructs the surface from the scene's start with the
// scene's optimizer settings, recording the geometry error against the truth. It needs no
// OpenImageIO, so it runs on a GPU machine that lacks it (scripts/reconstruction.py runs the
// same experiment through `caustic design` and its EXR targets).
//
//   caustic_reconstruct SCENE --truth SURFACE -o DIR
//       [--method auto|gauss-newton|lbfgs|spsa|annealing|hybrid]
//       [--iterations N] [--seed S] [--backend cpu|cuda|auto] [--target-samples N]
//       [--start SURFACE]
//
// DIR receives convergence.csv (the columns of `caustic design --reference`), surface.json
// and summary.json.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <string>

#include "caustic/base/error.h"
#include "caustic/base/file_util.h"
#include "caustic/design/backend.h"
#include "caustic/design/design.h"
#include "caustic/design_output.h"
#include "caustic/scene/geometry_error.h"
#include "caustic/scene/scene_io.h"

namespace {

using namespace caustic;

struct Args {
    std::string scene, truth, out, method, backend = "auto", start;
    int iterations = 0, targetSamples = 262144;
    long long seed = -1;
    unsigned targetSeed = 7;
};

int run(const Args& a) {
    std::filesystem::create_directories(a.out);
    const LoadedScene loaded = loadScene(a.scene);
    const Scene& scene = loaded.scene;
    const Surface truth = loadSurface(a.truth);
    checkSurfaceFitsScene(truth, scene, a.truth);
    const Surface start = a.start.empty() ? initialSurface(scene) : loadSurface(a.start);
    DesignConfig config = parseDesignConfig(loaded.raw, a.scene);
    for (OptimizerMethod m :
         {OptimizerMethod::Auto, OptimizerMethod::GaussNewton, OptimizerMethod::Lbfgs,
          OptimizerMethod::Spsa, OptimizerMethod::Annealing, OptimizerMethod::Hybrid})
        if (a.method == methodName(m)) config.method = m;
    if (a.iterations > 0) {
        config.spsa.iterations = config.annealing.iterations = a.iterations;
        config.gradient.gaussNewton.iterations = config.gradient.lbfgs.evaluations = a.iterations;
        config.givenKeys.push_back("iterations");
    }
    if (a.seed >= 0) config.spsa.seed = config.annealing.seed = static_cast<std::uint32_t>(a.seed);
    const Backend backend = resolveBackend(parseBackend(a.backend));

    // The target: the truth's caustic with another sampler and far more samples.
    RenderSettings ts = RenderSettings::fromScene(scene.render);
    ts.sampler = makeSamplerParams(Sampler::Jittered, a.targetSamples, a.targetSeed);
    ts.samplesPerPatch = ts.sampler.samplesPerPatch;
    Image target(scene.receiver.width, scene.receiver.height);
    makeRenderer(scene, truth.grid(), ts, backend)
        ->render(truth.heightsMm().data(), 1, target.pixels.data());

    auto renderer =
        makeRenderer(scene, start.grid(), RenderSettings::fromScene(scene.render), backend);
    std::string csv = convergenceCsvHeader(true);
    OptimizerCallbacks cb;
    cb.progress = [&](const ProgressRecord& r, const std::vector<double>& h) {
        const GeometryError g = geometryError(start.withParameters(h), truth);
        csv += convergenceCsvRow(r, &g);
    };
    const RendererFactory factory = [&](const RenderSettings& rs) {
        return makeRenderer(scene, start.grid(), rs, backend);
    };
    const DesignOutcome o = runDesign(scene, start, target, *renderer, config, cb, factory);
    const GeometryError g = geometryError(o.best, truth);
    const double seconds = o.result.seconds;
    const nlohmann::json summary = {
        {"scene", a.scene},
        {"truth", a.truth},
        {"backend", renderer->name()},
        {"device", backend == Backend::Cuda ? cudaDeviceDescription() : std::string("cpu")},
        {"target",
         {{"sampler", "jittered"}, {"samples_per_patch", a.targetSamples}, {"seed", a.targetSeed}}},
        {"method", o.method},
        {"optimizer", designConfigToJson(config)},
        {"calibration", o.calibration},
        {"evaluations", o.result.evaluations},
        {"seconds", seconds},
        {"initial_mse", o.initialMse},
        {"best_mse", o.result.bestMse},
        {"geometry_error",
         {{"rms_mm", g.rmsMm},
          {"rms_offset_removed_mm", g.rmsOffsetRemovedMm},
          {"mean_offset_mm", g.meanOffsetMm},
          {"max_abs_mm", g.maxAbsMm}}}};
    const std::filesystem::path dir(a.out);
    writeFileAtomic((dir / "convergence.csv").string(), csv);
    saveSurface(o.best, (dir / "surface.json").string());
    writeFileAtomic((dir / "summary.json").string(), summary.dump(1) + "\n");
    std::printf(
        "%s %s: %lld evaluations, %.1f s, mse %.3e -> %.3e, geometry %.5f mm RMS "
        "(%.5f offset removed)\n",
        a.scene.c_str(), methodName(o.methodUsed), static_cast<long long>(o.result.evaluations),
        seconds, o.initialMse, o.result.bestMse, g.rmsMm, g.rmsOffsetRemovedMm);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"reconstruct a known surface from its caustic (the paper's section 6)"};
    Args a;
    app.add_option("scene", a.scene, "scene with an optimizer section")->required();
    app.add_option("--truth", a.truth, "the surface whose caustic is the target")->required();
    app.add_option("-o,--output", a.out, "output folder")->required();
    app.add_option("--method", a.method)
        ->check(CLI::IsMember({"auto", "gauss-newton", "lbfgs", "spsa", "annealing", "hybrid"}));
    app.add_option("--iterations", a.iterations)->check(CLI::PositiveNumber);
    app.add_option("--seed", a.seed);
    app.add_option("--backend", a.backend)->check(CLI::IsMember({"cpu", "cuda", "auto"}));
    app.add_option("--start", a.start, "start from this surface instead of the scene's init");
    app.add_option("--target-samples", a.targetSamples, "jittered samples per patch of the target");
    CLI11_PARSE(app, argc, argv);
    try {
        return run(a);
    } catch (const caustic::InputError& e) {
        std::fprintf(stderr, "caustic_reconstruct: %s\n", e.what());
        return 2;
    }
}
