// Pixel operations on receiver images that the objective and the reports share.
#pragma once

#include <cstdint>
#include <vector>

#include "caustic/base/image.h"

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
//
// With step s > 1 the blurred image is kept only every s pixels along each axis (D B: the
// pixels s*i + s/2, the last row and column clamped to the image): a blur wide against s
// leaves nothing between those samples that they miss, so an objective compares the same
// images on s^2 times fewer values, at a cost that does not grow with sigma
// (comparisonStep). Rows run in parallel; every value is summed in one fixed order, so the
// result does not depend on the thread count.
class GaussianFilter {
  public:
    GaussianFilter(int width, int height, double sigmaPx, int step = 1);
    // The step that keeps a sigma-pixel blur's information: floor(sigma / 2), at least 1.
    // Its samples alias by exp(-2 pi^2) ~ 3e-9 of the amplitude at their Nyquist frequency.
    static int comparisonStep(double sigmaPx);

    double sigmaPx() const { return sigma_; }
    int step() const { return step_; }
    bool identity() const { return kernel_.size() <= 1 && step_ == 1; }
    int outputWidth() const { return static_cast<int>(xs_.size()); }
    int outputHeight() const { return static_cast<int>(ys_.size()); }
    std::int64_t outputCount() const { return std::int64_t(xs_.size()) * std::int64_t(ys_.size()); }
    int width() const { return width_; }
    int height() const { return height_; }
    // The 2r+1 weights (summing to 1; {1} for sigma 0) and the columns and rows D keeps: what
    // another implementation of apply and applyTranspose needs to give the same bits.
    const std::vector<double>& weights() const { return kernel_; }
    const std::vector<int>& columns() const { return xs_; }
    const std::vector<int>& rows() const { return ys_; }

    // out = D B in: width*height values in, outputCount() out (row-major, x fastest). In and
    // out may be the same buffer when step is 1.
    void apply(const double* in, double* out) const;
    // out = (D B)^T in = B D^T in: outputCount() values in, width*height out (different
    // buffers unless step is 1). With step 1, the same as apply.
    void applyTranspose(const double* in, double* out) const;

  private:
    int width_, height_;
    double sigma_;
    int step_;
    std::vector<double> kernel_;  // 2r+1 weights summing to 1
    std::vector<int> xs_, ys_;    // the pixel columns and rows that D keeps
    mutable std::vector<double> scratch_;
};

}  // namespace caustic
