#include "caustic/target_io.h"

#include <algorithm>

#include "caustic/error.h"
#include "caustic/image_io.h"
#include "caustic/image_ops.h"

namespace caustic {

Image loadTarget(const Scene& scene) {
    if (!scene.target.present)
        throw InputError(scene.path, "/target",
                         "missing required key (expected {\"image\": PATH})");
    Image img;
    try {
        img = readImageLuminance(scene.target.imagePath);
    } catch (const InputError& e) {
        throw InputError(scene.path, "/target/image", e.what());
    }
    for (double v : img.pixels)
        if (v < 0)
            throw InputError(
                scene.path, "/target/image",
                "expected an image without negative values: " + scene.target.imagePath);
    if (!(img.sum() > 0))
        throw InputError(scene.path, "/target/image",
                         "expected an image with some light in it, got an all-black image: " +
                             scene.target.imagePath);
    img = resampleImage(img, scene.receiver.width, scene.receiver.height);
    // The resampling filter rings around sharp edges (a single bright pixel: -1e-8 of its
    // value); a target has no negative light, so the ringing is cut off.
    for (double& v : img.pixels) v = std::max(v, 0.0);
    return gaussianBlur(img, scene.target.blurSigmaPx);
}

}  // namespace caustic
