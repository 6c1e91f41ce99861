// Pieces the subcommands share: loading a scene with its surface, naming outputs.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "caustic/base/image.h"
#include "caustic/render/renderer.h"
#include "caustic/scene/scene.h"
#include "caustic/scene/scene_io.h"
#include "caustic/scene/surface.h"

namespace caustic::cli {

struct SceneAndSurface {
    LoadedScene loaded;
    Surface surface;
};

// Loads the scene and either the surface file (checked to fit) or the scene's initial
// surface, then checks them together (scene_check.h).
SceneAndSurface loadSceneAndSurface(const std::string& scenePath, const std::string& surfacePath);

// Options every rendering command takes.
struct RenderFlags {
    int samplesPerPatch = 0;  // 0: the scene's
    std::string splat;        // "": the scene's
    std::string sampler;      // "": the scene's
    long long seed = -1;      // < 0: the scene's render seed
    int threads = 0;          // 0: all cores
    std::string backend = "auto";
    std::string quality;  // "": the scene's; draft, standard or final (docs/speed-accuracy.md)
    int cudaDevice = 0;   // the CUDA backend's device
};
// Samples per patch of a --quality preset, chosen on the measured Pareto front of render
// error against time (docs/speed-accuracy.md): draft 256, standard 2048, final 16384, with the
// Hammersley sampler (which dominates random and jittered at every budget measured).
int qualitySamplesPerPatch(const std::string& quality);
void addRenderFlags(CLI::App* cmd, RenderFlags* flags);
RenderSettings applyRenderFlags(const Scene& scene, const RenderFlags& flags, Scene* adjusted);

// The renderer for a backend name ("cpu", "cuda", "auto").
std::unique_ptr<Renderer> makeRenderer(const Scene& scene, const SurfaceGrid& grid,
                                       const RenderSettings& settings, const RenderFlags& flags);

// "out.exr" or "out.png" -> {"out.exr", "out.png"}; anything else is an InputError.
std::pair<std::string, std::string> exrAndPngPaths(const std::string& path);

}  // namespace caustic::cli
