// caustic render SCENE [--surface FILE] -o IMAGE
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <utility>

#include "caustic/base/error.h"
#include "caustic/base/file_util.h"
#include "caustic/base/npy.h"
#include "caustic/image_io.h"
#include "caustic/target_io.h"
#include "cli_common.h"
#include "commands.h"

namespace caustic::cli {

namespace {

namespace fs = std::filesystem;

struct RenderArgs {
    std::string scene, surface, output;
    RenderFlags flags;
};

// Whether two paths name one file (the second need not exist yet).
bool sameFile(const std::string& a, const std::string& b) {
    std::error_code ec;
    const fs::path pa = fs::weakly_canonical(a, ec);
    if (ec) return false;
    const fs::path pb = fs::weakly_canonical(b, ec);
    return !ec && pa == pb;
}

void runRender(const RenderArgs& a) {
    // IMAGE.npy: the irradiance as a NumPy array (every build); else the EXR and the PNG.
    const bool npy = std::filesystem::path(a.output).extension() == ".npy";
    const auto [exrPath, pngPath] =
        npy ? std::pair<std::string, std::string>{} : exrAndPngPaths(a.output);
    checkWritable(npy ? a.output : exrPath);
    if (!npy) checkWritable(pngPath);
    const SceneAndSurface in = loadSceneAndSurface(a.scene, a.surface);
    // The scene's target is read as `info` and `design` read it, so that a scene they refuse
    // is refused here too, before anything is written; except when this render writes that
    // very image (making a target from a known surface).
    const TargetSpec& target = in.loaded.scene.target;
    const bool writesTarget =
        npy ? sameFile(target.imagePath, a.output)
            : sameFile(target.imagePath, exrPath) || sameFile(target.imagePath, pngPath);
    if (target.present && !writesTarget) loadTarget(in.loaded.scene);
    Scene scene;
    const RenderSettings settings = applyRenderFlags(in.loaded.scene, a.flags, &scene);
    // (After the inputs, whose errors come first; before the render.)
    if (!npy && !imageIoAvailable())
        throw InputError(a.output, "",
                         "expected an output ending in .npy: this build has no OpenImageIO "
                         "to write EXR or PNG (configure with -DCAUSTIC_WITH_OPENIMAGEIO=ON)");
    auto renderer = makeRenderer(scene, in.surface.grid(), settings, a.flags);

    const auto t0 = std::chrono::steady_clock::now();
    Image img(scene.receiver.width, scene.receiver.height);
    renderer->render(in.surface.heightsMm().data(), 1, img.pixels.data());
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    double white = 0;
    if (npy) {
        writeNpy(a.output, img);
    } else {
        writeExr(exrPath, img);
        white = writeViewablePng(pngPath, img);
    }
    const double fluxW = img.sum() * scene.receiver.pixelAreaMm2();
    std::printf("rendered %lld samples (%d patches x %d) in %.3f s on %s\n",
                static_cast<long long>(renderer->samplesPerEvaluation()),
                in.surface.grid().patchCount(), settings.samplesPerPatch, seconds,
                renderer->name().c_str());
    std::printf("flux on the receiver: %.6g W; peak irradiance %.6g W/mm^2\n", fluxW,
                *std::max_element(img.pixels.begin(), img.pixels.end()));
    std::printf("wrote %s (linear irradiance, W/mm^2%s)\n",
                npy ? a.output.c_str() : exrPath.c_str(), npy ? "; row 0 at +y" : "");
    if (npy) return;
    // The PNG read back as a target (8-bit: sRGB) is irradiance / white, clipped at 1.
    std::printf(
        "wrote %s (viewable: 8-bit sRGB of irradiance / %.6g W/mm^2, the 99.9th "
        "percentile; brighter pixels clip)\n",
        pngPath.c_str(), white);
}

}  // namespace

void addRenderCommand(CLI::App& app) {
    auto args = std::make_shared<RenderArgs>();
    CLI::App* cmd =
        app.add_subcommand("render", "render the caustic a surface casts on the receiver");
    cmd->add_option("scene", args->scene, "scene file (JSON, docs/scene-format.md)")->required();
    cmd->add_option("--surface", args->surface,
                    "surface file (default: the scene's initial surface)");
    cmd->add_option("-o,--output", args->output,
                    "output image: IMAGE.exr and IMAGE.png are written, or IMAGE.npy (a NumPy "
                    "array, the one format of a build without OpenImageIO)")
        ->required();
    addRenderFlags(cmd, &args->flags);
    cmd->callback([args] { runRender(*args); });
}

}  // namespace caustic::cli
