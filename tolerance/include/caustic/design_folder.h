// A design folder, as `caustic design` writes it:
//   scene.json    a self-contained scene (docs/scene-format.md) whose surface.init is
//                 {"type": "file", "path": "surface.json"} and whose target.image is "target.exr"
//   surface.json  the designed surface
//   target.exr    the target as the objective used it: irradiance in W/mm^2 at the receiver's
//                 resolution, scaled to the design's flux and blurred
//   summary.json  the design's settings and final MSE (optional)
// Any scene works as long as it names a surface and a target; the folder's scene.json is
// just where the tolerance study looks.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "caustic/base/image.h"
#include "caustic/scene/scene_io.h"
#include "caustic/scene/surface.h"

namespace caustic {

struct DesignFolder {
    std::string folder;     // as given
    std::string scenePath;  // folder/scene.json, or the file given
    LoadedScene loaded;
    Surface surface;
    Image target;            // W/mm^2, receiver resolution
    nlohmann::json summary;  // null when there is no summary.json
};

// `path` is the folder or its scene file. Raises InputError for a missing or malformed
// scene, surface, target or summary, and when the scene has no target.
DesignFolder loadDesignFolder(const std::string& path);

}  // namespace caustic
