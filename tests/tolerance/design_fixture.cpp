#include "design_fixture.h"

#include <cmath>
#include <fstream>

#include "caustic/base/image_ops.h"
#include "caustic/image_io.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/scene_io.h"

namespace caustic::test {

namespace fs = std::filesystem;
using nlohmann::json;

json smallMirrorScene() {
    return json::parse(R"({
      "version": 1,
      "name": "test mirror",
      "light": {"type": "point", "position": [0, 0, 45], "intensity": 1000},
      "surface": {"type": "bspline", "aperture": {"x": [-40, 40], "y": [-40, 40]},
                  "control_points": [16, 16],
                  "init": {"type": "paraboloid", "vertex_z": 0, "focal_length": 50}},
      "material": {"type": "reflective", "reflectance": 1},
      "receiver": {"z": 300, "x": [-120, 120], "y": [-120, 120], "resolution": [64, 64]},
      "render": {"samples_per_patch": 256}
    })");
}

DesignFolder makeDesign(const json& sceneJson, double bumpMm) {
    DesignFolder d;
    d.folder = "<memory>";
    d.scenePath = "<memory>/scene.json";
    json j = sceneJson;
    j["target"] = {{"image", "target.exr"}};
    d.loaded = parseScene(j, d.scenePath);
    const Scene& scene = d.loaded.scene;
    const Surface start = makeInitialSurface(scene.surface);
    d.surface = start;
    // Fixed bumps (a deterministic pattern, not random: the fixture never changes).
    const double bx[4] = {-15, 12, 5, -8}, by[4] = {10, 14, -16, -5};
    const double amp[4] = {1.0, -0.7, 0.8, -0.5};
    d.surface.fitFunction([&](double x, double y) {
        double z = start.heightAt(x, y);
        for (int k = 0; k < 4; ++k)
            z += bumpMm * amp[k] *
                 std::exp(-((x - bx[k]) * (x - bx[k]) + (y - by[k]) * (y - by[k])) / 200.0);
        return z;
    });
    CpuRenderer r(scene, d.surface.grid(), RenderSettings::fromScene(scene.render));
    d.target = gaussianBlur(r.render(d.surface), 1.0);
    return d;
}

void writeDesignFolder(const fs::path& dir, const json& sceneJson, double bumpMm) {
    const DesignFolder d = makeDesign(sceneJson, bumpMm);
    fs::create_directories(dir);
    json j = sceneJson;
    j["surface"]["init"] = {{"type", "file"}, {"path", "surface.json"}};
    j["target"] = {{"image", "target.exr"}};
    std::ofstream(dir / "scene.json") << j.dump(2);
    saveSurface(d.surface, (dir / "surface.json").string());
    // EXR holds float: the folder's target is the in-memory one rounded to float.
    writeExr((dir / "target.exr").string(), d.target);
    std::ofstream(dir / "summary.json") << json{{"kind", "synthetic"}, {"final_mse", 0.0}}.dump(2);
}

}  // namespace caustic::test
