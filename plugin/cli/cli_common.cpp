#include "cli_common.h"

#include <filesystem>

#include "caustic/base/error.h"
#include "caustic/design/backend.h"
#include "caustic/render/scene_check.h"
#include "number_checks.h"

namespace caustic::cli {

SceneAndSurface loadSceneAndSurface(const std::string& scenePath, const std::string& surfacePath) {
    SceneAndSurface out{loadScene(scenePath), {}};
    if (!surfacePath.empty()) {
        out.surface = loadSurface(surfacePath);
        checkSurfaceFitsScene(out.surface, out.loaded.scene, surfacePath);
    } else {
        out.surface = initialSurface(out.loaded.scene);
    }
    checkSceneWithSurface(out.loaded.scene, out.surface);
    return out;
}

int qualitySamplesPerPatch(const std::string& quality) {
    if (quality == "draft") return 256;
    if (quality == "final") return 16384;
    return 2048;  // standard
}

void addRenderFlags(CLI::App* cmd, RenderFlags* flags) {
    cmd->add_option("--samples", flags->samplesPerPatch,
                    "samples per patch (default: the scene's render.samples_per_patch)")
        ->check(wholeNumber(1, 1 << 24));
    cmd->add_option("--quality", flags->quality,
                    "draft, standard or final: samples per patch from docs/speed-accuracy.md "
                    "(--samples overrides)")
        ->check(CLI::IsMember({"draft", "standard", "final"}));
    cmd->add_option("--splat", flags->splat, "nearest (the paper) or bilinear")
        ->check(CLI::IsMember({"nearest", "bilinear"}));
    cmd->add_option("--sampler", flags->sampler, "hammersley (the paper), random or jittered")
        ->check(CLI::IsMember({"hammersley", "random", "jittered"}));
    cmd->add_option("--render-seed", flags->seed, "seed of the random and jittered samplers")
        ->check(wholeNumber(0, 4294967295ll));
    cmd->add_option("--threads", flags->threads, "CPU threads (default: all cores)")
        ->check(wholeNumber(1, 4096));
    cmd->add_option("--backend", flags->backend, "cpu, cuda or auto (CUDA when a GPU is present)")
        ->check(CLI::IsMember({"cpu", "cuda", "auto"}));
}

RenderSettings applyRenderFlags(const Scene& scene, const RenderFlags& flags, Scene* adjusted) {
    *adjusted = scene;
    if (!flags.quality.empty()) {
        adjusted->render.samplesPerPatch = qualitySamplesPerPatch(flags.quality);
        adjusted->render.sampler = Sampler::Hammersley;
    }
    if (flags.samplesPerPatch > 0) adjusted->render.samplesPerPatch = flags.samplesPerPatch;
    if (!flags.splat.empty())
        adjusted->render.splat =
            flags.splat == "nearest" ? SplatKind::Nearest : SplatKind::Bilinear;
    if (!flags.sampler.empty())
        adjusted->render.sampler = flags.sampler == "random"     ? Sampler::Random
                                   : flags.sampler == "jittered" ? Sampler::Jittered
                                                                 : Sampler::Hammersley;
    if (flags.seed >= 0) adjusted->render.seed = static_cast<std::uint32_t>(flags.seed);
    checkSampleBudget(*adjusted, adjusted->render.samplesPerPatch, "",
                      flags.samplesPerPatch > 0 ? "--samples" : "--quality");
    return RenderSettings::fromScene(adjusted->render);
}

std::unique_ptr<Renderer> makeRenderer(const Scene& scene, const SurfaceGrid& grid,
                                       const RenderSettings& settings, const RenderFlags& flags) {
    BackendOptions o;
    o.cpuThreads = flags.threads;
    o.cudaDevice = flags.cudaDevice;
    return caustic::makeRenderer(scene, grid, settings, parseBackend(flags.backend), o);
}

std::pair<std::string, std::string> exrAndPngPaths(const std::string& path) {
    const std::filesystem::path p(path);
    const std::string ext = p.extension().string();
    if (ext != ".exr" && ext != ".png")
        throw InputError(path, "",
                         "expected an output image ending in .exr or .png "
                         "(both are written: linear EXR and a viewable PNG), or .npy");
    std::filesystem::path exr = p, png = p;
    exr.replace_extension(".exr");
    png.replace_extension(".png");
    return {exr.string(), png.string()};
}

}  // namespace caustic::cli
