#include "caustic/image_ops.h"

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

GaussianFilter::GaussianFilter(int width, int height, double sigmaPx)
    : width_(width), height_(height), sigma_(sigmaPx > 0 ? sigmaPx : 0) {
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

void GaussianFilter::apply(const double* in, double* out) const {
    const std::size_t n = std::size_t(width_) * height_;
    if (identity()) {
        if (out != in) std::copy(in, in + n, out);
        return;
    }
    const int r = static_cast<int>(kernel_.size() / 2);
    const int w = width_, h = height_;
    scratch_.resize(n);
    double* tmp = scratch_.data();
    for (int y = 0; y < h; ++y) {
        const double* row = in + std::size_t(y) * w;
        for (int x = 0; x < w; ++x) {
            const int i0 = std::max(-r, -x), i1 = std::min(r, w - 1 - x);
            double acc = 0;
            for (int i = i0; i <= i1; ++i) acc += kernel_[i + r] * row[x + i];
            tmp[std::size_t(y) * w + x] = acc;
        }
    }
    for (int y = 0; y < h; ++y) {
        const int i0 = std::max(-r, -y), i1 = std::min(r, h - 1 - y);
        double* o = out + std::size_t(y) * w;
        for (int x = 0; x < w; ++x) o[x] = 0;
        for (int i = i0; i <= i1; ++i) {
            const double k = kernel_[i + r];
            const double* t = tmp + std::size_t(y + i) * w;
            for (int x = 0; x < w; ++x) o[x] += k * t[x];
        }
    }
}

}  // namespace caustic
