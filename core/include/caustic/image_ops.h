// Pixel operations on receiver images that the objective and the reports share.
#pragma once

#include "caustic/image.h"

namespace caustic {

// Separable Gaussian blur with standard deviation sigmaPx pixels (kernel cut at 4 sigma,
// renormalised at the borders so that a constant image stays constant). sigma 0: a copy.
Image gaussianBlur(const Image& img, double sigmaPx);

}  // namespace caustic
