#include "caustic/target_io.h"

#include <algorithm>
#include <string>

#include "caustic/base/error.h"
#include "caustic/base/image_ops.h"
#include "caustic/image_io.h"

namespace caustic {

LoadedTarget loadTarget(const Scene& scene) {
    if (!scene.target.present)
        throw InputError(scene.path, "/target",
                         "missing required key (expected {\"image\": PATH})");
    LinearImage read;
    try {
        read = readImageLuminance(scene.target.imagePath, scene.target.encoding);
    } catch (const InputError& e) {
        throw InputError(scene.path, "/target/image", e.what());
    }
    if (scene.target.irradiance && !read.floatingPoint && read.bitsPerSample <= 8)
        throw InputError(scene.path, "/target/values",
                         "expected \"relative\" for an 8-bit image (" + scene.target.imagePath +
                             "): its codes are a picture scaled to the white it was drawn or "
                             "written with, not W/mm^2; an irradiance target needs a float or "
                             "16-bit image, such as the EXR caustic writes beside its PNG");
    Image img = std::move(read.image);
    for (double v : img.pixels)
        if (v < 0)
            throw InputError(
                scene.path, "/target/image",
                "expected an image without negative values: " + scene.target.imagePath);
    if (!(img.sum() > 0))
        throw InputError(scene.path, "/target/image",
                         "expected an image with some light in it, got an all-black image: " +
                             scene.target.imagePath);
    if (!imageIoAvailable() &&
        (img.width != scene.receiver.width || img.height != scene.receiver.height))
        throw InputError(scene.path, "/target/image",
                         "expected an image of the receiver's " +
                             std::to_string(scene.receiver.width) + " x " +
                             std::to_string(scene.receiver.height) +
                             " pixels (a build without OpenImageIO does not resample), got " +
                             std::to_string(img.width) + " x " + std::to_string(img.height) + ": " +
                             scene.target.imagePath);
    img = resampleImage(img, scene.receiver.width, scene.receiver.height);
    // The resampling filter rings around sharp edges (a single bright pixel: -1e-8 of its
    // value); a target has no negative light, so the ringing is cut off.
    for (double& v : img.pixels) v = std::max(v, 0.0);
    LoadedTarget t;
    t.image = gaussianBlur(img, scene.target.blurSigmaPx);
    t.encoding = read.encoding;
    t.encodingFromScene = scene.target.encoding != ImageEncoding::ByFormat;
    t.sampleFormat = sampleFormatName(read);
    return t;
}

std::string describeEncoding(const LoadedTarget& t) {
    return std::string(imageEncodingName(t.encoding)) + " (" +
           (t.encodingFromScene ? "target.encoding; " : "") + t.sampleFormat + " image)";
}

}  // namespace caustic
