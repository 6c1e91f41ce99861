#include <OpenImageIO/color.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

#include "caustic/error.h"
#include "caustic/file_util.h"
#include "caustic/image_io.h"

namespace caustic {

namespace {

std::string lastError(const std::string& fallback) {
    std::string e = OIIO::geterror();
    if (e.empty()) return fallback;
    std::replace(e.begin(), e.end(), '\n', ' ');
    return e;
}

// The sRGB code of a linear value in [0, 1] (clamped), OpenImageIO's curve: the same library
// undoes it when a target is read.
double srgbEncode(double x) {
    return OIIO::linear_to_sRGB(static_cast<float>(std::clamp(x, 0.0, 1.0)));
}

void writeWith(const std::string& path, const OIIO::ImageSpec& spec, OIIO::TypeDesc type,
               const void* data) {
    writeViaTemporary(path, [&](const std::string& tmp) {
        auto out = OIIO::ImageOutput::create(tmp);
        if (!out)
            throw InputError(path, "", "cannot write: " + lastError("unsupported image format"));
        if (!out->open(tmp, spec)) throw InputError(path, "", "cannot write: " + out->geterror());
        if (!out->write_image(type, data)) {
            const std::string e = out->geterror();
            out->close();
            throw InputError(path, "", "cannot write: " + e);
        }
        if (!out->close()) throw InputError(path, "", "cannot write: " + out->geterror());
    });
}

}  // namespace

bool imageIoAvailable() {
    return true;
}

LinearImage readImageLuminance(const std::string& path, ImageEncoding encoding) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
        throw InputError(path, "", "cannot read the image: no such file");
    auto in = OIIO::ImageInput::open(path);
    if (!in)
        throw InputError(path, "", "cannot read the image (" + lastError("unknown format") + ")");
    const OIIO::ImageSpec spec = in->spec();
    const int w = spec.width, h = spec.height, nch = spec.nchannels;
    if (w <= 0 || h <= 0 || nch <= 0)
        throw InputError(path, "", "cannot read the image: it has no pixels");
    LinearImage out;
    out.floatingPoint = spec.format.is_floating_point();
    // Formats that pack fewer bits (1-, 2-, 4-bit PNG, 12-bit TIFF) say so; the readers
    // expand them to the next whole type, full code to full code.
    out.bitsPerSample =
        spec.get_int_attribute("oiio:BitsPerSample", int(8 * spec.format.basesize()));
    out.encoding = encoding == ImageEncoding::ByFormat
                       ? encodingForSampleFormat(out.bitsPerSample, out.floatingPoint)
                       : encoding;
    std::vector<float> data(std::size_t(w) * h * nch);
    if (!in->read_image(0, 0, 0, nch, OIIO::TypeDesc::FLOAT, data.data()))
        throw InputError(path, "", "cannot read the image (" + in->geterror() + ")");
    in->close();
    const bool srgb = out.encoding == ImageEncoding::Srgb;
    auto decode = [srgb](float v) { return srgb ? double(OIIO::sRGB_to_linear(v)) : double(v); };
    int alpha = spec.alpha_channel;
    out.image = Image(w, h);
    for (std::int64_t p = 0; p < std::int64_t(w) * h; ++p) {
        const float* px = &data[p * nch];
        double v;
        if (nch >= 3 && !(alpha >= 0 && alpha < 3)) {
            // Luminance is a weighted sum of light: of the decoded channels, not of the codes.
            v = 0.2126 * decode(px[0]) + 0.7152 * decode(px[1]) + 0.0722 * decode(px[2]);
        } else {
            v = decode(px[0]);  // grey, or grey + alpha
        }
        if (!std::isfinite(v))
            throw InputError(path, "",
                             "expected finite pixel values, found NaN or Inf at pixel (" +
                                 std::to_string(p % w) + ", " + std::to_string(p / w) + ")");
        out.image.pixels[p] = v;
    }
    return out;
}

Image resampleImage(const Image& img, int width, int height) {
    if (img.width == width && img.height == height) return img;
    std::vector<float> src(img.pixels.begin(), img.pixels.end());
    OIIO::ImageSpec sspec(img.width, img.height, 1, OIIO::TypeDesc::FLOAT);
    OIIO::ImageBuf in(sspec, src.data());
    OIIO::ImageSpec dspec(width, height, 1, OIIO::TypeDesc::FLOAT);
    OIIO::ImageBuf out(dspec);
    if (!OIIO::ImageBufAlgo::resize(out, in)) {
        CAUSTIC_CHECK(!"OpenImageIO resize failed");
    }
    std::vector<float> dst(std::size_t(width) * height);
    out.get_pixels(OIIO::ROI(0, width, 0, height, 0, 1, 0, 1), OIIO::TypeDesc::FLOAT, dst.data());
    Image r(width, height);
    for (std::size_t i = 0; i < dst.size(); ++i) r.pixels[i] = dst[i];
    return r;
}

void writeExr(const std::string& path, const Image& img) {
    OIIO::ImageSpec spec(img.width, img.height, 1, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"Y"};
    spec.attribute("compression", "zip");
    std::vector<float> data(img.pixels.begin(), img.pixels.end());
    writeWith(path, spec, OIIO::TypeDesc::FLOAT, data.data());
}

double writeViewablePng(const std::string& path, const Image& img, double white) {
    if (white <= 0) {
        std::vector<double> v(img.pixels);
        if (!v.empty()) {
            const std::size_t k = std::min(v.size() - 1, std::size_t(0.999 * double(v.size())));
            std::nth_element(v.begin(), v.begin() + k, v.end());
            white = v[k];
        }
        if (!(white > 0)) white = *std::max_element(img.pixels.begin(), img.pixels.end());
        if (!(white > 0)) white = 1;
    }
    std::vector<unsigned char> data(img.pixels.size());
    for (std::size_t i = 0; i < data.size(); ++i)
        data[i] =
            static_cast<unsigned char>(std::lround(255.0 * srgbEncode(img.pixels[i] / white)));
    OIIO::ImageSpec spec(img.width, img.height, 1, OIIO::TypeDesc::UINT8);
    writeWith(path, spec, OIIO::TypeDesc::UINT8, data.data());
    return white;
}

void writeDifferencePng(const std::string& path, const Image& diff, double limit) {
    if (limit <= 0) {
        for (double v : diff.pixels) limit = std::max(limit, std::fabs(v));
        if (!(limit > 0)) limit = 1;
    }
    std::vector<unsigned char> data(diff.pixels.size() * 3);
    for (std::size_t i = 0; i < diff.pixels.size(); ++i) {
        const double t = std::clamp(diff.pixels[i] / limit, -1.0, 1.0);
        // White at zero, red for too much light, blue for too little.
        const double r = t < 0 ? 1 + t : 1, g = 1 - std::fabs(t), b = t > 0 ? 1 - t : 1;
        data[3 * i + 0] = static_cast<unsigned char>(std::lround(255 * srgbEncode(r)));
        data[3 * i + 1] = static_cast<unsigned char>(std::lround(255 * srgbEncode(g)));
        data[3 * i + 2] = static_cast<unsigned char>(std::lround(255 * srgbEncode(b)));
    }
    OIIO::ImageSpec spec(diff.width, diff.height, 3, OIIO::TypeDesc::UINT8);
    writeWith(path, spec, OIIO::TypeDesc::UINT8, data.data());
}

int readImageInfo(const std::string& path, int* width, int* height) {
    auto in = OIIO::ImageInput::open(path);
    if (!in)
        throw InputError(path, "", "cannot read the image (" + lastError("unknown format") + ")");
    *width = in->spec().width;
    *height = in->spec().height;
    return in->spec().nchannels;
}

}  // namespace caustic
