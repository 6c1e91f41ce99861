// The build without OpenImageIO (CAUSTIC_WITH_OPENIMAGEIO=OFF, e.g. a GPU machine with only
// the engine's dependencies): targets are NumPy .npy files (npy_image.h); other image files
// are unavailable and say so.
#include "caustic/base/error.h"
#include "caustic/base/file_util.h"
#include "caustic/base/npy.h"
#include "caustic/image_io.h"
#include "npy_image.h"

namespace caustic {

namespace {
[[noreturn]] void unavailable(const std::string& path) {
    throw InputError(path, "",
                     "image files need OpenImageIO, and this build has none "
                     "(configure with -DCAUSTIC_WITH_OPENIMAGEIO=ON)");
}
// Whether the file at `path` is an .npy file; InputError for any other file.
void requireNpy(const std::string& path) {
    if (!isNpy(readFileHead(path, 16, "an image file")))
        throw InputError(path, "",
                         "cannot read the image: expected a NumPy .npy file, the only image "
                         "format of a build without OpenImageIO (configure with "
                         "-DCAUSTIC_WITH_OPENIMAGEIO=ON for PNG, JPEG, TIFF, OpenEXR, ...)");
}
}  // namespace

bool imageIoAvailable() {
    return false;
}
ImageHeader readImageHeader(const std::string& path) {
    requireNpy(path);
    return npyImageHeader(path);
}
LinearImage readImageLuminance(const std::string& path, ImageEncoding encoding) {
    requireNpy(path);
    return readNpyLuminance(path, encoding);
}
Image resampleImage(const Image& img, int width, int height) {
    if (img.width == width && img.height == height) return img;
    unavailable("");
}
void writeExr(const std::string& path, const Image&) {
    unavailable(path);
}
double writeViewablePng(const std::string& path, const Image&, double) {
    unavailable(path);
}
void writeDifferencePng(const std::string& path, const Image&, double) {
    unavailable(path);
}
int readImageInfo(const std::string& path, int* width, int* height) {
    const ImageHeader h = readImageHeader(path);
    *width = h.width;
    *height = h.height;
    return h.channels;
}

}  // namespace caustic
