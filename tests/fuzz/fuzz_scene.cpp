// libFuzzer target: scene files (scene_io.h), with the tolerance section (tolerance_study.h)
// and, for scenes small enough to check quickly, the checks that need the surface
// (scene_check.h). Any outcome but a value or an InputError is a finding: a crash, a
// sanitizer report, another exception (which would be exit code 1, not 2), a CHECK.
#include <cstddef>
#include <cstdint>
#include <string>

#include "caustic/base/error.h"
#include "caustic/base/json_file.h"
#include "caustic/render/scene_check.h"
#include "caustic/scene/scene_io.h"
#include "caustic/tolerance_study.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        // A path with no folder behind it: surface and target files it names are missing.
        const nlohmann::json j = caustic::parseJsonText(text, "/nonexistent/scene.json");
        const caustic::LoadedScene ls = caustic::parseScene(j, "/nonexistent/scene.json");
        caustic::ToleranceOptions o;
        caustic::readToleranceSection(ls.raw, "/nonexistent/scene.json", &o);
        const caustic::Scene& s = ls.scene;
        const long long patches = (s.surface.nx - 3ll) * (s.surface.ny - 3ll);
        if (patches <= 1024 && s.receiver.pixelCount() <= (1 << 16)) {
            const caustic::Surface surface = caustic::initialSurface(s);
            caustic::checkSceneWithSurface(s, surface);
        }
    } catch (const caustic::InputError&) {
    }
    return 0;
}
