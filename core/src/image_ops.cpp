#include "caustic/image_ops.h"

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

}  // namespace caustic
