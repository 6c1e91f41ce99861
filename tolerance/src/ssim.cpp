#include "caustic/ssim.h"

#include <algorithm>
#include <cmath>

#include "caustic/error.h"

namespace caustic {

namespace {

constexpr int kRadius = 5;  // 11 taps
constexpr double kSigma = 1.5;

struct Window {
    double w[2 * kRadius + 1];
    Window() {
        double s = 0;
        for (int i = -kRadius; i <= kRadius; ++i)
            s += w[i + kRadius] = std::exp(-0.5 * i * i / (kSigma * kSigma));
        for (double& v : w) v /= s;
    }
};

const Window& window() {
    static const Window win;
    return win;
}

// Separable weighted local mean of src (w x h), renormalised where the window is cut.
void localMean(const double* src, int w, int h, double* tmp, double* out) {
    const double* k = window().w;
    for (int y = 0; y < h; ++y) {
        const double* row = src + std::size_t(y) * w;
        for (int x = 0; x < w; ++x) {
            double acc = 0, ws = 0;
            const int a = std::max(0, x - kRadius), b = std::min(w - 1, x + kRadius);
            for (int xx = a; xx <= b; ++xx) {
                acc += k[xx - x + kRadius] * row[xx];
                ws += k[xx - x + kRadius];
            }
            tmp[std::size_t(y) * w + x] = acc / ws;
        }
    }
    for (int y = 0; y < h; ++y) {
        const int a = std::max(0, y - kRadius), b = std::min(h - 1, y + kRadius);
        double ws = 0;
        for (int yy = a; yy <= b; ++yy) ws += k[yy - y + kRadius];
        double* o = out + std::size_t(y) * w;
        std::fill(o, o + w, 0.0);
        for (int yy = a; yy <= b; ++yy) {
            const double kw = k[yy - y + kRadius] / ws;
            const double* t = tmp + std::size_t(yy) * w;
            for (int x = 0; x < w; ++x) o[x] += kw * t[x];
        }
    }
}

// The pixel range the mean runs over along an axis of n pixels.
void validRange(int n, int* lo, int* hi) {
    if (n >= 2 * kRadius + 1) {
        *lo = kRadius;
        *hi = n - kRadius;
    } else {
        *lo = 0;
        *hi = n;
    }
}

}  // namespace

SsimReference::SsimReference(const Image& reference, double dynamicRange)
    : w_(reference.width), h_(reference.height) {
    CAUSTIC_CHECK_GT(dynamicRange, 0.0);
    c1_ = (0.01 * dynamicRange) * (0.01 * dynamicRange);
    c2_ = (0.03 * dynamicRange) * (0.03 * dynamicRange);
    const std::size_t n = reference.pixels.size();
    ref_ = reference.pixels;
    std::vector<double> sq(n), tmp(n);
    for (std::size_t i = 0; i < n; ++i) sq[i] = ref_[i] * ref_[i];
    mu_.resize(n);
    sq_.resize(n);
    localMean(ref_.data(), w_, h_, tmp.data(), mu_.data());
    localMean(sq.data(), w_, h_, tmp.data(), sq_.data());
}

double SsimReference::compare(const double* pixels) const {
    const std::size_t n = ref_.size();
    std::vector<double> prod(n), sq(n), tmp(n), mu(n), musq(n), muxy(n);
    for (std::size_t i = 0; i < n; ++i) {
        prod[i] = pixels[i] * ref_[i];
        sq[i] = pixels[i] * pixels[i];
    }
    localMean(pixels, w_, h_, tmp.data(), mu.data());
    localMean(sq.data(), w_, h_, tmp.data(), musq.data());
    localMean(prod.data(), w_, h_, tmp.data(), muxy.data());
    int x0, x1, y0, y1;
    validRange(w_, &x0, &x1);
    validRange(h_, &y0, &y1);
    double acc = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const std::size_t i = std::size_t(y) * w_ + x;
            const double mx = mu[i], my = mu_[i];
            const double vx = musq[i] - mx * mx, vy = sq_[i] - my * my;
            const double cxy = muxy[i] - mx * my;
            acc += ((2 * mx * my + c1_) * (2 * cxy + c2_)) /
                   ((mx * mx + my * my + c1_) * (vx + vy + c2_));
        }
    return acc / (double(x1 - x0) * double(y1 - y0));
}

double ssim(const Image& a, const Image& b, double dynamicRange) {
    CAUSTIC_CHECK_EQ(a.width, b.width);
    CAUSTIC_CHECK_EQ(a.height, b.height);
    return SsimReference(b, dynamicRange).compare(a.pixels.data());
}

}  // namespace caustic
