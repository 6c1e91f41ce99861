#include "caustic/image_fit.h"

#include <algorithm>

#include "caustic/error.h"

namespace caustic {

ImageFit::ImageFit(Renderer& renderer, const Image& target, double blurSigmaPx)
    : renderer_(renderer),
      pixels_(renderer.scene().receiver.pixelCount()),
      blur_(renderer.scene().receiver.width, renderer.scene().receiver.height, blurSigmaPx),
      target_(target.pixels) {
    CAUSTIC_CHECK_EQ(target.size(), pixels_);
    blurredTarget_.resize(pixels_);
    blur_.apply(target_.data(), blurredTarget_.data());
    image_.resize(pixels_);
    scratch_.resize(pixels_);
}

double ImageFit::value(const double* heights, double* residual) {
    renderer_.render(heights, 1, image_.data());
    ++renders_;
    double* r = residual ? residual : scratch_.data();
    blur_.apply(image_.data(), r);
    double acc = 0;
    for (std::int64_t k = 0; k < pixels_; ++k) {
        r[k] -= blurredTarget_[k];
        acc += r[k] * r[k];
    }
    return acc / static_cast<double>(pixels_);
}

void ImageFit::values(const double* heights, int batch, double* f) {
    renders_ += batch;
    if (blur_.identity()) {
        renderer_.mse(heights, batch, target_.data(), f);
        return;
    }
    std::vector<double> images(std::size_t(batch) * pixels_);
    renderer_.render(heights, batch, images.data());
    for (int b = 0; b < batch; ++b) {
        double* img = images.data() + std::size_t(b) * pixels_;
        blur_.apply(img, img);
        double acc = 0;
        for (std::int64_t k = 0; k < pixels_; ++k) {
            const double d = img[k] - blurredTarget_[k];
            acc += d * d;
        }
        f[b] = acc / static_cast<double>(pixels_);
    }
}

double ImageFit::valueAndGradient(const double* heights, double* gradient, double* residual) {
    std::vector<double> r(pixels_);
    const double f = value(heights, r.data());
    if (residual) std::copy(r.begin(), r.end(), residual);
    // d f / d h = 2/N J^T B r (B symmetric).
    blur_.apply(r.data(), r.data());
    const double s = 2.0 / static_cast<double>(pixels_);
    for (double& v : r) v *= s;
    renderer_.jacobianTransposeVector(heights, r.data(), gradient);
    ++derivativePasses_;
    return f;
}

void ImageFit::residualJacobianVector(const double* heights, const double* v, double* out) {
    renderer_.jacobianVector(heights, v, out);
    ++derivativePasses_;
    blur_.apply(out, out);
}

void ImageFit::residualJacobianTransposeVector(const double* heights, const double* w,
                                               double* out) {
    blur_.apply(w, scratch_.data());
    renderer_.jacobianTransposeVector(heights, scratch_.data(), out);
    ++derivativePasses_;
}

}  // namespace caustic
