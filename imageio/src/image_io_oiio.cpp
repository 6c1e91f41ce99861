#include <OpenImageIO/color.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <vector>

#include "caustic/base/error.h"
#include "caustic/base/file_util.h"
#include "caustic/base/npy.h"
#include "caustic/exr_header.h"
#include "caustic/image_io.h"
#include "npy_image.h"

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

// OpenImageIO 2.4 leaves libpng's default handlers in place, which print "libpng error: ..."
// and "libpng warning: ..." lines to stderr (a warning even for many valid files); the
// error is also kept by OpenImageIO, and goes into the InputError. So while a reader runs,
// file descriptor 2 points to /dev/null: a bad image stays one line. Other threads' stderr
// is lost for that while (milliseconds; reads happen before a run starts).
class QuietStderr {
  public:
    QuietStderr() : lock_(mutex()) {
        std::fflush(stderr);
        saved_ = ::dup(STDERR_FILENO);
        const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
        if (saved_ >= 0 && null >= 0) ::dup2(null, STDERR_FILENO);
        if (null >= 0) ::close(null);
    }
    ~QuietStderr() {
        std::fflush(stderr);
        if (saved_ >= 0) {
            ::dup2(saved_, STDERR_FILENO);
            ::close(saved_);
        }
    }
    QuietStderr(const QuietStderr&) = delete;
    QuietStderr& operator=(const QuietStderr&) = delete;

  private:
    static std::mutex& mutex() {
        static std::mutex m;
        return m;
    }
    std::lock_guard<std::mutex> lock_;
    int saved_ = -1;
};

// The format a file's first bytes announce, as OpenImageIO names it; "" for none we read.
// Only these formats' readers ever see a user's bytes (OpenImageIO would otherwise try
// every reader it has on a file it does not recognise).
std::string sniffFormat(const std::string& head) {
    auto starts = [&](const char* magic, std::size_t n) {
        return head.size() >= n && head.compare(0, n, magic, n) == 0;
    };
    if (starts("\x89PNG\r\n\x1a\n", 8)) return "png";
    if (starts("\xff\xd8\xff", 3)) return "jpeg";
    if (starts("II*\0", 4) || starts("MM\0*", 4) || starts("II+\0", 4) || starts("MM\0+", 4))
        return "tiff";
    if (starts("\x76\x2f\x31\x01", 4)) return "openexr";
    if (starts("BM", 2)) return "bmp";
    if (head.size() >= 2 && head[0] == 'P' && head[1] >= '1' && head[1] <= '6') return "pnm";
    if (starts("#?RADIANCE", 10) || starts("#?RGBE", 6)) return "hdr";
    return "";
}

// OpenEXR headers are read from the first MiB (real ones take a few KiB).
constexpr std::size_t kMaxExrHeaderBytes = std::size_t(1) << 20;

// The open reader of `path` with its header checked (readImageHeader's contract).
std::unique_ptr<OIIO::ImageInput> openChecked(const std::string& path, ImageHeader* header) {
    const std::string format = sniffFormat(readFileHead(path, 16, "an image file"));
    if (format.empty())
        throw InputError(path, "",
                         "cannot read the image: expected a PNG, JPEG, TIFF, OpenEXR, BMP, PNM, "
                         "Radiance HDR or NumPy .npy file, got none of these");
    if (format == "openexr") {
        std::error_code ec;
        const std::uint64_t bytes = std::filesystem::file_size(path, ec);
        const std::string problem = exrHeaderProblem(
            readFileHead(path, kMaxExrHeaderBytes, "an image file"), ec ? 0 : bytes);
        if (!problem.empty())
            throw InputError(path, "",
                             "cannot read the image: a corrupt OpenEXR header (" + problem + ")");
    }
    auto in = OIIO::ImageInput::create(format);
    if (!in) throw InputError(path, "", "cannot read the image: no " + format + " reader");
    OIIO::ImageSpec spec;
    bool opened;
    {
        QuietStderr quiet;
        opened = in->open(path, spec);
    }
    if (!opened) {
        std::string e = in->geterror();
        std::replace(e.begin(), e.end(), '\n', ' ');
        throw InputError(path, "",
                         "cannot read the image (" + (e.empty() ? "corrupt " + format : e) + ")");
    }
    const long long w = spec.width, h = spec.height;
    if (w <= 0 || h <= 0 || spec.nchannels <= 0)
        throw InputError(path, "", "cannot read the image: it has no pixels");
    if (w > kMaxImageSidePx || h > kMaxImageSidePx || w * h > kMaxImagePixels)
        throw InputError(path, "",
                         "expected an image of at most " + std::to_string(kMaxImageSidePx) +
                             " pixels a side and " + std::to_string(kMaxImagePixels) +
                             " pixels in all, got " + std::to_string(w) + " x " +
                             std::to_string(h));
    if (spec.nchannels > kMaxImageChannels)
        throw InputError(path, "",
                         "expected an image of at most " + std::to_string(kMaxImageChannels) +
                             " channels, got " + std::to_string(spec.nchannels));
    if (spec.deep || spec.depth > 1)
        throw InputError(path, "", "expected a flat 2-D image, got deep or volume data");
    *header = {format, spec.width, spec.height, spec.nchannels};
    return in;
}

}  // namespace

bool imageIoAvailable() {
    return true;
}

ImageHeader readImageHeader(const std::string& path) {
    if (isNpy(readFileHead(path, 16, "an image file"))) return npyImageHeader(path);
    ImageHeader h;
    openChecked(path, &h)->close();
    return h;
}

LinearImage readImageLuminance(const std::string& path, ImageEncoding encoding) {
    if (isNpy(readFileHead(path, 16, "an image file"))) return readNpyLuminance(path, encoding);
    ImageHeader header;
    auto in = openChecked(path, &header);
    const OIIO::ImageSpec& spec = in->spec();
    const int w = header.width, h = header.height;
    const int alpha = spec.alpha_channel;
    // Rec. 709 luminance of the first three channels, or the first channel alone (grey, or
    // grey + alpha); only those are read.
    const bool rgb = header.channels >= 3 && !(alpha >= 0 && alpha < 3);
    const int nch = rgb ? 3 : 1;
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
    bool read;
    {
        QuietStderr quiet;
        read = in->read_image(0, 0, 0, nch, OIIO::TypeDesc::FLOAT, data.data());
    }
    // OpenImageIO 2.4's TIFF reader returns true for a strip cut short, with the error kept:
    // an error message means the pixels were not all read.
    std::string e = in->geterror();
    if (!read || !e.empty()) {
        std::replace(e.begin(), e.end(), '\n', ' ');
        throw InputError(
            path, "",
            "cannot read the image (" + (e.empty() ? "corrupt " + header.format : e) + ")");
    }
    in->close();
    const bool srgb = out.encoding == ImageEncoding::Srgb;
    auto decode = [srgb](float v) { return srgb ? double(OIIO::sRGB_to_linear(v)) : double(v); };
    out.image = Image(w, h);
    for (std::int64_t p = 0; p < std::int64_t(w) * h; ++p) {
        const float* px = &data[p * nch];
        // Luminance is a weighted sum of light: of the decoded channels, not of the codes.
        const double v =
            rgb ? 0.2126 * decode(px[0]) + 0.7152 * decode(px[1]) + 0.0722 * decode(px[2])
                : decode(px[0]);  // grey, or grey + alpha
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
    // No capture date (OpenImageIO stamps the time otherwise): the same image, the same bytes.
    spec.attribute("DateTime", "");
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
    const ImageHeader h = readImageHeader(path);
    *width = h.width;
    *height = h.height;
    return h.channels;
}

}  // namespace caustic
