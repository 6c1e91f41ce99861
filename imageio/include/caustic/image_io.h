// Image files through OpenImageIO: targets in (PNG, JPEG, TIFF, OpenEXR, BMP, PNM or
// Radiance HDR, told by their first bytes, not their name; 8-bit, 16-bit or float; grey or
// RGB, alpha ignored), results out as linear EXR and viewable PNG. Every write is atomic
// (file_util.h). NumPy .npy files (core's npy.h: 2-D float32 or float64) are read in every
// build, also told by their first bytes. Without OpenImageIO the library still links, reads
// .npy files, and every other call raises InputError saying so (resampleImage: unless the
// size is already the one asked for).
#pragma once

#include <string>

#include "caustic/base/image.h"
#include "caustic/base/image_encoding.h"
#include "caustic/base/image_limits.h"

namespace caustic {

bool imageIoAvailable();

// The largest image read is kMaxImageSidePx a side and kMaxImagePixels in all
// (image_limits.h), with at most kMaxImageChannels channels.
inline constexpr int kMaxImageChannels = 64;

// What a file's header says, read without decoding a pixel.
struct ImageHeader {
    std::string format;  // OpenImageIO's name: "png", "jpeg", "tiff", "openexr", "bmp", ...;
                         // "npy" for a NumPy array
    int width = 0, height = 0, channels = 0;
};

// The header of an image file: one of the formats above (by its magic bytes), a regular
// file, one 2-D image (no deep or volume data) within the limits above. Raises
// InputError(path, "", ...) otherwise.
ImageHeader readImageHeader(const std::string& path);

// An image file's luminance in linear values, and how it was decoded.
struct LinearImage {
    Image image;  // one channel; integer formats give [0, 1] (full code = 1)
    ImageEncoding encoding = ImageEncoding::Linear;  // what was undone: Srgb or Linear
    int bitsPerSample = 0;                           // as stored: 1 to 8, 16, 32, ...
    bool floatingPoint = false;                      // half or float samples (EXR, float TIFF)
};

// "8-bit", "16-bit", "16-bit float", "32-bit float": the sample format of an image read.
inline std::string sampleFormatName(const LinearImage& img) {
    return std::to_string(img.bitsPerSample) + "-bit" + (img.floatingPoint ? " float" : "");
}

// Reads an image as one linear channel. `encoding` ByFormat applies the rule of
// image_encoding.h (8 bits or fewer per sample: sRGB; 16-bit and float: linear); Srgb or
// Linear override it. Each colour channel is decoded (the sRGB curve undone, or taken as
// stored), then RGB(A) becomes Rec. 709 luminance 0.2126 R + 0.7152 G + 0.0722 B; grey is
// decoded as it is; alpha is ignored. Row 0 is the top of the picture. Raises
// InputError(path, ...) for missing, unreadable or corrupt files, non-finite values and
// every header readImageHeader refuses.
LinearImage readImageLuminance(const std::string& path,
                               ImageEncoding encoding = ImageEncoding::ByFormat);

// Resamples to width x height with OpenImageIO's default filter (area-weighted when
// shrinking), keeping the mean value.
Image resampleImage(const Image& img, int width, int height);

// Writes a one-channel float EXR ("Y"), values unchanged. Extra metadata as string pairs.
void writeExr(const std::string& path, const Image& img);

// Writes an 8-bit grey PNG for viewing: value / whiteValue clamped to [0, 1], then the sRGB
// transfer curve, rounded to the nearest code. whiteValue <= 0 picks the image's 99.9th
// percentile. Returns the white used. Read back (readImageLuminance: 8-bit is sRGB), the file
// gives min(value / white, 1) to within half a code, in linear light: at most
// 1 - sRGB^-1(254.5/255) = 1.14/255 just below the white, under 1/255 below 0.8 of it.
double writeViewablePng(const std::string& path, const Image& img, double whiteValue = 0);

// Writes an 8-bit RGB PNG of a signed image with a diverging map: blue < 0 < red, white at 0,
// full colour at +-limit (limit <= 0: the largest magnitude).
void writeDifferencePng(const std::string& path, const Image& diff, double limit = 0);

// Reads an 8-bit or float image as RGB rows, for tests and reports: returns channels.
int readImageInfo(const std::string& path, int* width, int* height);

}  // namespace caustic
