// NumPy .npy targets (core's npy.h) as image_io.h reads images, in every build: image_io_oiio
// and image_io_none hand a file that starts with the .npy magic to these.
#pragma once

#include <string>

#include "caustic/base/image_encoding.h"
#include "caustic/image_io.h"

namespace caustic {

// readImageHeader of an .npy file: format "npy", one channel.
ImageHeader npyImageHeader(const std::string& path);

// readImageLuminance of an .npy file: float32 or float64 values, linear by the format rule
// (image_encoding.h); `encoding` Srgb undoes the sRGB curve instead.
LinearImage readNpyLuminance(const std::string& path, ImageEncoding encoding);

}  // namespace caustic
