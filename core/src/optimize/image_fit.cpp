#include "caustic/optimize/image_fit.h"

#include <algorithm>
#include <cmath>

#include "caustic/base/error.h"
#include "caustic/base/scope_seconds.h"

namespace caustic {

ImageFit::ImageFit(Renderer& renderer, const Image& target, double blurSigmaPx)
    : renderer_(renderer),
      pixels_(renderer.scene().receiver.pixelCount()),
      blur_(renderer.scene().receiver.width, renderer.scene().receiver.height, blurSigmaPx,
            GaussianFilter::comparisonStep(blurSigmaPx)),
      residuals_(blur_.outputCount()),
      target_(target.pixels) {
    CAUSTIC_CHECK_EQ(target.size(), pixels_);
    blurredTarget_.resize(residuals_);
    blur_.apply(target_.data(), blurredTarget_.data());
    image_.resize(pixels_);
    scratch_.resize(pixels_);
    filtered_.resize(residuals_);
}

double ImageFit::value(const double* heights, double* residual) {
    ++renders_;
    const std::uint64_t key = keyFor(tape_, TapeCall::FitValue, heights, std::size_t(dimension()));
    double f = 0;
    if (tape_ && tape_->replay(key, &f, 1)) {
        if (residual) std::fill_n(residual, residuals_, NAN);
        return f;
    }
    f = render(heights, residual);
    if (tape_) tape_->record(key, &f, 1);
    return f;
}

double ImageFit::render(const double* heights, double* residual) {
    double* r = residual ? residual : scratch_.data();
    if (renderer_.filtersOnDevice()) {
        // Rendered, blurred and differenced on the device (the blur inside the render's time).
        ScopeSeconds t(seconds_.render);
        renderer_.filteredResidual(heights, blur_, blurredTarget_.data(), r);
    } else {
        {
            ScopeSeconds t(seconds_.render);
            renderer_.render(heights, 1, image_.data());
        }
        ScopeSeconds t(seconds_.blur);
        blur_.apply(image_.data(), r);
        for (std::int64_t k = 0; k < residuals_; ++k) r[k] -= blurredTarget_[k];
    }
    double acc = 0;
    for (std::int64_t k = 0; k < residuals_; ++k) acc += r[k] * r[k];
    return acc / static_cast<double>(residuals_);
}

void ImageFit::values(const double* heights, int batch, double* f) {
    renders_ += batch;
    taped(tape_, keyFor(tape_, TapeCall::FitValues, heights, std::size_t(batch) * dimension()), f,
          std::size_t(batch), [&] { renderValues(heights, batch, f); });
}

void ImageFit::renderValues(const double* heights, int batch, double* f) {
    if (blur_.identity()) {
        ScopeSeconds t(seconds_.render);
        renderer_.mse(heights, batch, target_.data(), f);
        return;
    }
    std::vector<double> images(std::size_t(batch) * pixels_);
    {
        ScopeSeconds t(seconds_.render);
        renderer_.render(heights, batch, images.data());
    }
    ScopeSeconds t(seconds_.blur);
    for (int b = 0; b < batch; ++b) {
        double* img = images.data() + std::size_t(b) * pixels_;
        blur_.apply(img, scratch_.data());
        double acc = 0;
        for (std::int64_t k = 0; k < residuals_; ++k) {
            const double d = scratch_[k] - blurredTarget_[k];
            acc += d * d;
        }
        f[b] = acc / static_cast<double>(residuals_);
    }
}

double ImageFit::valueAndGradient(const double* heights, double* gradient, double* residual) {
    ++renders_;
    ++derivativePasses_;
    const std::size_t n = std::size_t(dimension());
    const std::uint64_t key = keyFor(tape_, TapeCall::FitGradient, heights, n);
    std::vector<double> out(n + 1);
    if (tape_ && tape_->replay(key, out.data(), n + 1)) {
        std::copy(out.begin() + 1, out.end(), gradient);
        if (residual) std::fill_n(residual, residuals_, NAN);
        return out[0];
    }
    std::vector<double> r(residuals_), p(pixels_);
    const double f = render(heights, r.data());
    if (residual) std::copy(r.begin(), r.end(), residual);
    // d f / d h = 2/N J^T (D B)^T r.
    {
        ScopeSeconds t(seconds_.blur);
        blur_.applyTranspose(r.data(), p.data());
    }
    const double s = 2.0 / static_cast<double>(residuals_);
    for (double& v : p) v *= s;
    {
        ScopeSeconds t(seconds_.derivatives);
        renderer_.jacobianTransposeVector(heights, p.data(), gradient);
    }
    if (tape_) {
        out[0] = f;
        std::copy(gradient, gradient + n, out.begin() + 1);
        tape_->record(key, out.data(), n + 1);
    }
    return f;
}

void ImageFit::residualJacobianVector(const double* heights, const double* v, double* out) {
    ++derivativePasses_;
    const std::size_t n = std::size_t(dimension());
    const std::uint64_t key = keyFor(tape_, TapeCall::FitJacobian, heights, n, v, n);
    if (tape_ && tape_->replay(key, nullptr, 0)) {
        std::fill_n(out, residuals_, NAN);
        return;
    }
    double* jv = blur_.step() == 1 ? out : image_.data();
    {
        ScopeSeconds t(seconds_.derivatives);
        renderer_.jacobianVector(heights, v, jv);
    }
    ScopeSeconds t(seconds_.blur);
    blur_.apply(jv, out);
    if (tape_) tape_->record(key, nullptr, 0);
}

void ImageFit::residualJacobianTransposeVector(const double* heights, const double* w,
                                               double* out) {
    ++derivativePasses_;
    // w is not in the key: replayed, it is a NaN residual (the header's contract).
    const std::size_t n = std::size_t(dimension());
    taped(tape_, keyFor(tape_, TapeCall::FitJacobianT, heights, n), out, n, [&] {
        if (renderer_.filtersOnDevice()) {
            ScopeSeconds t(seconds_.derivatives);
            renderer_.filteredJacobianTransposeVector(heights, w, blur_, out);
            return;
        }
        {
            ScopeSeconds t(seconds_.blur);
            blur_.applyTranspose(w, scratch_.data());
        }
        ScopeSeconds t(seconds_.derivatives);
        renderer_.jacobianTransposeVector(heights, scratch_.data(), out);
    });
}

void ImageFit::residualNormalProduct(const double* heights, const double* v, double* out) {
    derivativePasses_ += 2;
    const std::size_t n = std::size_t(dimension());
    taped(tape_, keyFor(tape_, TapeCall::FitNormal, heights, n, v, n), out, n, [&] {
        if (renderer_.filtersOnDevice()) {
            // The blur runs on the device too, inside the passes' time.
            ScopeSeconds t(seconds_.derivatives);
            renderer_.jacobianNormalProduct(heights, v, blur_, out);
            return;
        }
        // Renderer::jacobianNormalProduct's sequence, each part timed.
        double* jv = image_.data();
        std::vector<double>& r = filtered_;
        {
            ScopeSeconds t(seconds_.derivatives);
            renderer_.jacobianVector(heights, v, jv);
        }
        {
            ScopeSeconds t(seconds_.blur);
            blur_.apply(jv, r.data());
            blur_.applyTranspose(r.data(), scratch_.data());
        }
        ScopeSeconds t(seconds_.derivatives);
        renderer_.jacobianTransposeVector(heights, scratch_.data(), out);
    });
}

}  // namespace caustic
