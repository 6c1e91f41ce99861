// The build without OpenImageIO (CAUSTIC_WITH_OPENIMAGEIO=OFF, e.g. a GPU machine with only
// the engine's dependencies): image files are unavailable and say so.
#include "caustic/error.h"
#include "caustic/image_io.h"

namespace caustic {

namespace {
[[noreturn]] void unavailable(const std::string& path) {
    throw InputError(path, "",
                     "image files need OpenImageIO, and this build has none "
                     "(configure with -DCAUSTIC_WITH_OPENIMAGEIO=ON)");
}
}  // namespace

bool imageIoAvailable() {
    return false;
}
ImageHeader readImageHeader(const std::string& path) {
    unavailable(path);
}
LinearImage readImageLuminance(const std::string& path, ImageEncoding) {
    unavailable(path);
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
int readImageInfo(const std::string& path, int*, int*) {
    unavailable(path);
}

}  // namespace caustic
