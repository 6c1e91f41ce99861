// How an image file's stored values relate to light (docs/scene-format.md, "target"): sRGB
// encoded (the values of a picture drawn or shown on a screen; the light they stand for is the
// sRGB curve undone) or linear (proportional to light). The rule, applied by the image reader
// (image_io.h): integer images of 8 bits or fewer per channel (PNG, JPEG, 8-bit TIFF) are
// sRGB; 16-bit integer and floating-point images (16-bit PNG and TIFF, EXR) are linear. A
// scene's target.encoding overrides the rule.
#pragma once

namespace caustic {

enum class ImageEncoding {
    ByFormat,  // the rule above decides from the file's sample format
    Srgb,      // the sRGB transfer curve is undone
    Linear,    // values are taken as stored
};

// The rule: integer samples of 8 bits or fewer are sRGB, wider integers and floats linear.
inline ImageEncoding encodingForSampleFormat(int bitsPerSample, bool floatingPoint) {
    return !floatingPoint && bitsPerSample <= 8 ? ImageEncoding::Srgb : ImageEncoding::Linear;
}

// "srgb", "linear" (the target.encoding values) or "by format".
inline const char* imageEncodingName(ImageEncoding e) {
    return e == ImageEncoding::Srgb ? "srgb" : e == ImageEncoding::Linear ? "linear" : "by format";
}

}  // namespace caustic
