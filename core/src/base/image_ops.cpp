#include "caustic/base/image_ops.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace caustic {

Image gaussianBlur(const Image& img, double sigmaPx) {
    if (!(sigmaPx > 0)) return img;
    const int r = std::max(1, static_cast<int>(std::ceil(4.0 * sigmaPx)));
    std::vector<double> k(2 * r + 1);
    for (int i = -r; i <= r; ++i) k[i + r] = std::exp(-0.5 * i * i / (sigmaPx * sigmaPx));
    const int w = img.width, h = img.height;
    Image tmp(w, h), out(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double acc = 0, wsum = 0;
            for (int i = -r; i <= r; ++i) {
                const int xx = x + i;
                if (xx < 0 || xx >= w) continue;
                acc += k[i + r] * img.at(xx, y);
                wsum += k[i + r];
            }
            tmp.at(x, y) = acc / wsum;
        }
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double acc = 0, wsum = 0;
            for (int i = -r; i <= r; ++i) {
                const int yy = y + i;
                if (yy < 0 || yy >= h) continue;
                acc += k[i + r] * tmp.at(x, yy);
                wsum += k[i + r];
            }
            out.at(x, y) = acc / wsum;
        }
    return out;
}

Image binned2x2(const Image& img) {
    Image out(img.width / 2, img.height / 2);
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            out.at(x, y) = 0.25 * (img.at(2 * x, 2 * y) + img.at(2 * x + 1, 2 * y) +
                                   img.at(2 * x, 2 * y + 1) + img.at(2 * x + 1, 2 * y + 1));
    return out;
}

double relativeRmsDifference(const Image& a, const Image& target, double blurPx) {
    const Image ab = binned2x2(gaussianBlur(a, blurPx));
    const Image tb = binned2x2(gaussianBlur(target, blurPx));
    double num = 0, den = 0;
    for (std::size_t i = 0; i < ab.pixels.size(); ++i) {
        const double d = ab.pixels[i] - tb.pixels[i];
        num += d * d;
        den += tb.pixels[i] * tb.pixels[i];
    }
    return den > 0 ? std::sqrt(num / den) : 0.0;
}

GaussianFilter::GaussianFilter(int width, int height, double sigmaPx, int step)
    : width_(width), height_(height), sigma_(sigmaPx > 0 ? sigmaPx : 0), step_(std::max(1, step)) {
    for (int x = 0; x < width_; x += step_) xs_.push_back(std::min(x + step_ / 2, width_ - 1));
    for (int y = 0; y < height_; y += step_) ys_.push_back(std::min(y + step_ / 2, height_ - 1));
    if (!(sigmaPx > 0)) {
        kernel_ = {1.0};
        return;
    }
    const int r = std::max(1, static_cast<int>(std::ceil(4.0 * sigmaPx)));
    kernel_.resize(2 * r + 1);
    double sum = 0;
    for (int i = -r; i <= r; ++i)
        sum += kernel_[i + r] = std::exp(-0.5 * i * i / (sigmaPx * sigmaPx));
    for (double& k : kernel_) k /= sum;
}

int GaussianFilter::comparisonStep(double sigmaPx) {
    return sigmaPx >= 4 ? static_cast<int>(std::floor(sigmaPx / 2)) : 1;
}

void GaussianFilter::apply(const double* in, double* out) const {
    const std::size_t n = std::size_t(width_) * height_;
    if (identity()) {
        if (out != in) std::copy(in, in + n, out);
        return;
    }
    const int r = static_cast<int>(kernel_.size() / 2);
    const int w = width_, h = height_;
    const int nxo = outputWidth(), nyo = outputHeight();
    // Along x at the kept columns, every row; then along y at the kept rows.
    scratch_.resize(std::size_t(h) * nxo);
    double* tmp = scratch_.data();
#pragma omp parallel for schedule(static)
    for (int y = 0; y < h; ++y) {
        const double* row = in + std::size_t(y) * w;
        for (int c = 0; c < nxo; ++c) {
            const int x = xs_[c];
            const int i0 = std::max(-r, -x), i1 = std::min(r, w - 1 - x);
            double acc = 0;
            for (int i = i0; i <= i1; ++i) acc += kernel_[i + r] * row[x + i];
            tmp[std::size_t(y) * nxo + c] = acc;
        }
    }
#pragma omp parallel for schedule(static)
    for (int j = 0; j < nyo; ++j) {
        const int y = ys_[j];
        const int i0 = std::max(-r, -y), i1 = std::min(r, h - 1 - y);
        double* o = out + std::size_t(j) * nxo;
        for (int c = 0; c < nxo; ++c) o[c] = 0;
        for (int i = i0; i <= i1; ++i) {
            const double k = kernel_[i + r];
            const double* t = tmp + std::size_t(y + i) * nxo;
            for (int c = 0; c < nxo; ++c) o[c] += k * t[c];
        }
    }
}

void GaussianFilter::applyTranspose(const double* in, double* out) const {
    if (step_ == 1) {
        apply(in, out);  // B is symmetric
        return;
    }
    const int r = static_cast<int>(kernel_.size() / 2);
    const int w = width_, h = height_, s = step_;
    const int nxo = outputWidth(), nyo = outputHeight();
    // Along y: every row gathers the kept rows within the kernel's reach (kernel symmetric).
    scratch_.resize(std::size_t(h) * nxo);
    double* tmp = scratch_.data();
#pragma omp parallel for schedule(static)
    for (int y = 0; y < h; ++y) {
        double* t = tmp + std::size_t(y) * nxo;
        for (int c = 0; c < nxo; ++c) t[c] = 0;
        const int j0 = std::max(0, (y - r - s) / s), j1 = std::min(nyo - 1, (y + r) / s + 1);
        for (int j = j0; j <= j1; ++j) {
            const int d = y - ys_[j];
            if (d < -r || d > r) continue;
            const double k = kernel_[d + r];
            const double* row = in + std::size_t(j) * nxo;
            for (int c = 0; c < nxo; ++c) t[c] += k * row[c];
        }
    }
    // Along x: each row scatters its kept columns over the kernel's reach.
#pragma omp parallel for schedule(static)
    for (int y = 0; y < h; ++y) {
        double* o = out + std::size_t(y) * w;
        const double* t = tmp + std::size_t(y) * nxo;
        for (int x = 0; x < w; ++x) o[x] = 0;
        for (int c = 0; c < nxo; ++c) {
            const int x = xs_[c];
            const int i0 = std::max(-r, -x), i1 = std::min(r, w - 1 - x);
            const double v = t[c];
            for (int i = i0; i <= i1; ++i) o[x + i] += kernel_[i + r] * v;
        }
    }
}

}  // namespace caustic
