// libFuzzer target: image files (image_io.h) as a scene's target is read: the header
// (format told by the first bytes, sizes checked before any pixel memory), then for small
// images the pixels. The bytes go to a file first, as the command reads them. NumPy .npy
// files (npy.h) are among the formats; their header parser also gets the bytes in memory.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "caustic/base/error.h"
#include "caustic/base/npy.h"
#include "caustic/image_io.h"

namespace {

std::string inputPath() {
    const char* tmp = std::getenv("TMPDIR");
    return std::string(tmp && *tmp ? tmp : "/tmp") + "/caustic_fuzz_image_" +
           std::to_string(::getpid()) + ".img";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const std::string path = inputPath();
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) std::abort();
    if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
    std::fclose(f);
    try {
        caustic::parseNpyHeader(std::string(reinterpret_cast<const char*>(data), size), size,
                                "fuzz.npy");
    } catch (const caustic::InputError&) {
    }
    try {
        const caustic::ImageHeader h = caustic::readImageHeader(path);
        if (static_cast<long long>(h.width) * h.height <= 4096) caustic::readImageLuminance(path);
    } catch (const caustic::InputError&) {
    }
    return 0;
}
