#include "caustic/design_folder.h"

#include <filesystem>

#include "caustic/base/error.h"
#include "caustic/render/scene_check.h"
#include "caustic/target_io.h"

namespace caustic {

namespace fs = std::filesystem;

DesignFolder loadDesignFolder(const std::string& path) {
    DesignFolder d;
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
        d.folder = path;
        d.scenePath = (fs::path(path) / "scene.json").string();
        if (!fs::is_regular_file(d.scenePath, ec))
            throw InputError(path, "",
                             "expected a design folder with a scene.json (as `caustic design` "
                             "writes it), found none");
    } else if (fs::is_regular_file(path, ec)) {
        d.scenePath = path;
        d.folder = fs::path(path).parent_path().string();
        if (d.folder.empty()) d.folder = ".";
    } else {
        throw InputError(path, "", "expected a design folder (or its scene.json), found nothing");
    }
    d.loaded = loadScene(d.scenePath);
    const Scene& scene = d.loaded.scene;
    if (!scene.target.present)
        throw InputError(d.scenePath, "/target",
                         "missing required key: the tolerance study compares with the target "
                         "(expected {\"image\": \"target.exr\"})");
    d.surface = initialSurface(scene);
    checkSceneWithSurface(scene, d.surface);
    d.target = loadTarget(scene).image;
    const fs::path summary = fs::path(d.folder) / "summary.json";
    if (fs::is_regular_file(summary, ec)) d.summary = readJsonFile(summary.string());
    return d;
}

}  // namespace caustic
