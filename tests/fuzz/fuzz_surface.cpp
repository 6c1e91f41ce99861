// libFuzzer target: surface files (scene_io.h). A surface that parses must survive its own
// writer: surfaceToJson of it parses again to the same heights, bit for bit.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "caustic/base/error.h"
#include "caustic/base/json_file.h"
#include "caustic/scene/scene_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        const nlohmann::json j = caustic::parseJsonText(text, "surface.json");
        const caustic::Surface s = caustic::parseSurface(j, "surface.json");
        const std::string again = caustic::surfaceToJson(s).dump(1);
        const caustic::Surface t =
            caustic::parseSurface(caustic::parseJsonText(again, "again.json"), "again.json");
        const auto& a = s.heightsMm();
        const auto& b = t.heightsMm();
        if (a.size() != b.size() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)))
            std::abort();  // the round trip changed a height
    } catch (const caustic::InputError&) {
    }
    return 0;
}
