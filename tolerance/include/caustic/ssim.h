// Structural similarity (Wang, Bovik, Sheikh and Simoncelli 2004, "Image quality assessment:
// from error visibility to structural similarity"), as in their reference implementation:
// an 11 x 11 Gaussian window of sigma 1.5 pixels, C1 = (0.01 L)^2, C2 = (0.03 L)^2 with L the
// dynamic range, and the mean of the SSIM map over the pixels whose window lies inside the
// image. Along an axis shorter than the window every pixel counts, with the window cut at
// the border and renormalised.
//   SSIM(x, y) = (2 mu_x mu_y + C1)(2 s_xy + C2) / ((mu_x^2 + mu_y^2 + C1)(s_x^2 + s_y^2 + C2))
// 1 for identical images, lower for any difference; in [-1, 1].
#pragma once

#include <vector>

#include "caustic/base/image.h"

namespace caustic {

// The local (windowed) mean and mean square of an image: what SSIM needs of each side.
struct SsimLocalStats {
    std::vector<double> mean, meanSquare;  // width*height each
};
void ssimLocalStats(const double* pixels, int width, int height, SsimLocalStats* out);

// The local statistics of a reference image, computed once and compared with many images.
class SsimReference {
  public:
    // dynamicRange: L in the image's unit (> 0).
    SsimReference(const Image& reference, double dynamicRange);

    // The mean SSIM of `pixels` (width*height values, the reference's layout) against the
    // reference; `stats` are the pixels' own (ssimLocalStats), so that one image compared
    // with several references computes them once. Thread-safe.
    double compare(const double* pixels, const SsimLocalStats& stats) const;
    double compare(const double* pixels) const;

    int width() const { return w_; }
    int height() const { return h_; }

  private:
    int w_, h_;
    double c1_, c2_;
    std::vector<double> ref_;
    SsimLocalStats stats_;
};

double ssim(const Image& a, const Image& b, double dynamicRange);

}  // namespace caustic
