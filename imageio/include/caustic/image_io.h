// Image files through OpenImageIO: targets in (PNG, JPEG, TIFF, OpenEXR, BMP, PNM or
// Radiance HDR, told by their first bytes, not their name; 8-bit, 16-bit or float; grey or
// RGB, alpha ignored), results out as linear EXR and viewable PNG. Every write is atomic
// (file_util.h). Without OpenImageIO the library still links and each call raises
// InputError saying so.
#pragma once

#include <string>

#include "caustic/image.h"

namespace caustic {

bool imageIoAvailable();

// The largest image read: 65536 pixels a side and 2^26 pixels (8192 x 8192) in all, the
// largest receiver. A header that claims more is refused before any pixel memory exists.
inline constexpr int kMaxImageSidePx = 65536;
inline constexpr long long kMaxImagePixels = 1ll << 26;
inline constexpr int kMaxImageChannels = 64;

// What a file's header says, read without decoding a pixel.
struct ImageHeader {
    std::string format;  // OpenImageIO's name: "png", "jpeg", "tiff", "openexr", "bmp", ...
    int width = 0, height = 0, channels = 0;
};

// The header of an image file: one of the formats above (by its magic bytes), a regular
// file, one 2-D image (no deep or volume data) within the limits above. Raises
// InputError(path, "", ...) otherwise.
ImageHeader readImageHeader(const std::string& path);

// Reads an image as one linear channel: grey as stored, RGB(A) as Rec. 709 luminance
// 0.2126 R + 0.7152 G + 0.0722 B (alpha ignored). Pixel values are taken as stored,
// normalised to [0, 1] for integer formats; no transfer curve is undone. Row 0 is the top of
// the picture. Raises InputError(path, ...) for missing, unreadable or corrupt files, and
// for every header readImageHeader refuses.
Image readImageLuminance(const std::string& path);

// Resamples to width x height with OpenImageIO's default filter (area-weighted when
// shrinking), keeping the mean value.
Image resampleImage(const Image& img, int width, int height);

// Writes a one-channel float EXR ("Y"), values unchanged. Extra metadata as string pairs.
void writeExr(const std::string& path, const Image& img);

// Writes an 8-bit grey PNG for viewing: value / whiteValue clamped to [0, 1], then the sRGB
// transfer curve. whiteValue <= 0 picks the image's 99.9th percentile.
void writeViewablePng(const std::string& path, const Image& img, double whiteValue = 0);

// Writes an 8-bit RGB PNG of a signed image with a diverging map: blue < 0 < red, white at 0,
// full colour at +-limit (limit <= 0: the largest magnitude).
void writeDifferencePng(const std::string& path, const Image& diff, double limit = 0);

// Reads an 8-bit or float image as RGB rows, for tests and reports: returns channels.
int readImageInfo(const std::string& path, int* width, int* height);

}  // namespace caustic
