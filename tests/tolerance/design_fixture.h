// Synthetic designs for the tolerance tests: a parabolic mirror plus smooth bumps whose target
// is its own caustic, laid out as `caustic design` writes a design folder.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "caustic/design_folder.h"

namespace caustic::test {

// A 16 x 16 control point parabolic mirror over 80 x 80 mm with a point light inside its
// focus and a 64 x 64 pixel receiver 300 mm away; 256 samples per patch.
nlohmann::json smallMirrorScene();

// The scene's starting surface plus Gaussian bumps (amplitude up to bumpMm, sigma 10 mm),
// and its caustic blurred by 1 pixel as the target. In memory: no files.
DesignFolder makeDesign(const nlohmann::json& scene, double bumpMm = 0.1);

// The same design written to `dir` (scene.json, surface.json, target.exr, summary.json).
void writeDesignFolder(const std::filesystem::path& dir, const nlohmann::json& scene,
                       double bumpMm = 0.1);

}  // namespace caustic::test
