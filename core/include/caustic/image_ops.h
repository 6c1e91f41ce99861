// Pixel operations on receiver images that the objective and the reports share.
#pragma once

#include <vector>

#include "caustic/image.h"

namespace caustic {

// Separable Gaussian blur with standard deviation sigmaPx pixels (kernel cut at 4 sigma,
// renormalised at the borders so that a constant image stays constant). sigma 0: a copy.
Image gaussianBlur(const Image& img, double sigmaPx);

// The mean of each 2 x 2 block (a last odd row or column is dropped).
Image binned2x2(const Image& img);

// How far a caustic is from its target, as the design suite and the design summary report it:
// both blurred by blurPx pixels (gaussianBlur; 0: raw), both binned 2 x 2 (binned2x2), then
// ||a - t|| / ||t|| (L2 over the binned pixels): the RMS difference as a share of the target's
// RMS. Binning and the blur keep a pixel's sample noise from counting as a difference.
double relativeRmsDifference(const Image& a, const Image& target, double blurPx);

// A Gaussian blur as a linear operator on width x height images, for objectives that compare
// blurred images: separable, kernel cut at 4 sigma, zero outside the image and not
// renormalised at the borders, so that it is symmetric (its transpose is itself: the adjoint
// of a blurred residual is the blurred adjoint). sigma 0: the identity.
class GaussianFilter {
  public:
    GaussianFilter(int width, int height, double sigmaPx);
    double sigmaPx() const { return sigma_; }
    bool identity() const { return kernel_.size() <= 1; }
    // out = B in (width*height values each; in and out may be the same buffer).
    void apply(const double* in, double* out) const;

  private:
    int width_, height_;
    double sigma_;
    std::vector<double> kernel_;  // 2r+1 weights summing to 1
    mutable std::vector<double> scratch_;
};

}  // namespace caustic
