// The scene's target image, ready for the objective: read (image_io.h), resampled to the
// receiver's resolution, blurred by the scene's blur_sigma. Values are relative (the
// objective rescales them to the flux the surface delivers).
#pragma once

#include "caustic/image.h"
#include "caustic/scene.h"

namespace caustic {

// Raises InputError naming the scene and /target/image when the scene has no target or the
// image cannot be read, and /target/image when it is all zero or negative.
Image loadTarget(const Scene& scene);

}  // namespace caustic
