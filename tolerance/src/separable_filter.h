// One separable filter for the tolerance metrics (SSIM's window, the renders' smoothing).
// Private to the module.
#pragma once

#include <algorithm>
#include <cstddef>

namespace caustic::detail {

// out = src filtered along x, then along y, by the symmetric kernel k[0..2r] (normalised:
// sum 1), renormalised where it is cut by the image's border, so that a constant image stays
// constant. tmp: w*h scratch values. out must not alias src or tmp.
inline void separableFilter(const double* src, int w, int h, const double* k, int r, double* tmp,
                            double* out) {
    for (int y = 0; y < h; ++y) {
        const double* row = src + std::size_t(y) * w;
        double* t = tmp + std::size_t(y) * w;
        // Interior columns: the whole kernel, tap by tap so that the loop over x vectorises.
        const int i0 = std::min(w, r), i1 = std::max(i0, w - r);
        std::fill(t + i0, t + i1, 0.0);
        for (int d = -r; d <= r; ++d) {
            const double kd = k[d + r];
            for (int x = i0; x < i1; ++x) t[x] += kd * row[x + d];
        }
        // Border columns: the kernel cut at the edge and renormalised.
        for (int x = 0; x < w; ++x) {
            if (x == i0) x = i1;
            if (x >= w) break;
            double acc = 0, ws = 0;
            const int a = std::max(0, x - r), b = std::min(w - 1, x + r);
            for (int xx = a; xx <= b; ++xx) {
                acc += k[xx - x + r] * row[xx];
                ws += k[xx - x + r];
            }
            t[x] = acc / ws;
        }
    }
    for (int y = 0; y < h; ++y) {
        const int a = std::max(0, y - r), b = std::min(h - 1, y + r);
        double ws = 0;
        for (int yy = a; yy <= b; ++yy) ws += k[yy - y + r];
        double* o = out + std::size_t(y) * w;
        std::fill(o, o + w, 0.0);
        for (int yy = a; yy <= b; ++yy) {
            const double kw = k[yy - y + r] / ws;
            const double* t = tmp + std::size_t(yy) * w;
            for (int x = 0; x < w; ++x) o[x] += kw * t[x];
        }
    }
}

}  // namespace caustic::detail
