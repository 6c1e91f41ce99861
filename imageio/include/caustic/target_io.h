// The scene's target image, ready for the objective: read (image_io.h) in the encoding the
// scene or the file's format says, resampled to the receiver's resolution (a build without
// OpenImageIO, which reads .npy targets only, needs that resolution), blurred by the scene's
// blur_sigma. Values are relative (the objective rescales them to the flux the
// surface delivers) unless the scene says "values": "irradiance" (W/mm^2 as decoded).
#pragma once

#include <string>

#include "caustic/base/image.h"
#include "caustic/base/image_encoding.h"
#include "caustic/scene/scene.h"

namespace caustic {

struct LoadedTarget {
    Image image;  // receiver width x height, row 0 at +y; >= 0 with some light in it
    ImageEncoding encoding = ImageEncoding::Linear;  // what was undone: Srgb or Linear
    bool encodingFromScene = false;  // true: target.encoding chose it; false: the format rule
    std::string sampleFormat;        // the file's, as sampleFormatName says: "8-bit", ...
};

// Raises InputError naming the scene and /target/image when the scene has no target or the
// image cannot be read, and /target/image when it is all zero or negative; /target/values
// when an 8-bit image is asked to hold irradiance (its codes are a picture's, scaled to the
// white it was drawn or written with: no W/mm^2 can be read from them).
LoadedTarget loadTarget(const Scene& scene);

// One line for people: "srgb (8-bit image)", "linear (32-bit float image)",
// "linear (target.encoding; 8-bit image)".
std::string describeEncoding(const LoadedTarget& target);

}  // namespace caustic
