#include "npy_image.h"

#include <cmath>
#include <cstdint>

#include "caustic/base/error.h"
#include "caustic/base/npy.h"

namespace caustic {

namespace {

// The sRGB transfer curve undone (IEC 61966-2-1), code in [0, 1] -> linear light: the
// formula OpenImageIO's sRGB_to_linear evaluates for the other formats.
double srgbToLinear(double code) {
    return code <= 0.04045 ? code / 12.92 : std::pow((code + 0.055) / 1.055, 2.4);
}

}  // namespace

ImageHeader npyImageHeader(const std::string& path) {
    const NpyHeader h = readNpyHeader(path);
    return {"npy", h.cols, h.rows, 1};
}

LinearImage readNpyLuminance(const std::string& path, ImageEncoding encoding) {
    NpyHeader h;
    LinearImage out;
    out.image = readNpy(path, &h);
    out.bitsPerSample = 8 * h.bytesPerValue;
    out.floatingPoint = true;
    out.encoding = encoding == ImageEncoding::ByFormat
                       ? encodingForSampleFormat(out.bitsPerSample, out.floatingPoint)
                       : encoding;
    if (out.encoding == ImageEncoding::Srgb)
        for (std::int64_t p = 0; p < out.image.size(); ++p) {
            double& v = out.image.pixels[p];
            v = srgbToLinear(v);
            // A finite code can decode to Inf (above about 10^128).
            if (!std::isfinite(v))
                throw InputError(path, "",
                                 "expected finite pixel values, found a value whose sRGB "
                                 "decoding is Inf at pixel (" +
                                     std::to_string(p % h.cols) + ", " +
                                     std::to_string(p / h.cols) + ")");
        }
    return out;
}

}  // namespace caustic
