#include "caustic/ssim.h"

#include <algorithm>
#include <cmath>

#include "caustic/base/error.h"
#include "separable_filter.h"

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

// The windowed local mean of src (w x h).
void localMean(const double* src, int w, int h, double* tmp, double* out) {
    detail::separableFilter(src, w, h, window().w, kRadius, tmp, out);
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

// Per-thread scratch: trials are measured in parallel, and fresh half-megabyte buffers per
// call would cost more in page faults than the filtering itself.
std::vector<double>& scratch(int k, std::size_t n) {
    thread_local std::vector<double> buffers[2];
    buffers[k].resize(n);
    return buffers[k];
}

}  // namespace

void ssimLocalStats(const double* pixels, int w, int h, SsimLocalStats* out) {
    const std::size_t n = std::size_t(w) * h;
    std::vector<double>& sq = scratch(0, n);
    std::vector<double>& tmp = scratch(1, n);
    for (std::size_t i = 0; i < n; ++i) sq[i] = pixels[i] * pixels[i];
    out->mean.resize(n);
    out->meanSquare.resize(n);
    localMean(pixels, w, h, tmp.data(), out->mean.data());
    localMean(sq.data(), w, h, tmp.data(), out->meanSquare.data());
}

SsimReference::SsimReference(const Image& reference, double dynamicRange)
    : w_(reference.width), h_(reference.height) {
    CAUSTIC_CHECK_GT(dynamicRange, 0.0);
    c1_ = (0.01 * dynamicRange) * (0.01 * dynamicRange);
    c2_ = (0.03 * dynamicRange) * (0.03 * dynamicRange);
    ref_ = reference.pixels;
    ssimLocalStats(ref_.data(), w_, h_, &stats_);
}

double SsimReference::compare(const double* pixels) const {
    thread_local SsimLocalStats stats;
    ssimLocalStats(pixels, w_, h_, &stats);
    return compare(pixels, stats);
}

double SsimReference::compare(const double* pixels, const SsimLocalStats& st) const {
    const std::size_t n = ref_.size();
    CAUSTIC_CHECK_EQ(st.mean.size(), n);
    std::vector<double>& prod = scratch(0, n);
    std::vector<double>& tmp = scratch(1, n);
    thread_local std::vector<double> muxy;
    muxy.resize(n);
    for (std::size_t i = 0; i < n; ++i) prod[i] = pixels[i] * ref_[i];
    localMean(prod.data(), w_, h_, tmp.data(), muxy.data());
    int x0, x1, y0, y1;
    validRange(w_, &x0, &x1);
    validRange(h_, &y0, &y1);
    double acc = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const std::size_t i = std::size_t(y) * w_ + x;
            const double mx = st.mean[i], my = stats_.mean[i];
            const double vx = st.meanSquare[i] - mx * mx, vy = stats_.meanSquare[i] - my * my;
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
