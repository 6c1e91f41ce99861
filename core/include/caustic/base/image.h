// A single-channel image on the receiver: width*height values, row-major, row 0 at the +y
// edge, columns from -x to +x (looking down the -z axis).
#pragma once

#include <cstdint>
#include <vector>

namespace caustic {

struct Image {
    int width = 0, height = 0;
    std::vector<double> pixels;  // width*height values; unit set by the producer

    Image() = default;
    Image(int w, int h, double fill = 0.0)
        : width(w), height(h), pixels(std::size_t(w) * h, fill) {}
    double& at(int col, int row) { return pixels[std::size_t(row) * width + col]; }
    double at(int col, int row) const { return pixels[std::size_t(row) * width + col]; }
    std::int64_t size() const { return std::int64_t(width) * height; }
    double sum() const {
        double s = 0;
        for (double v : pixels) s += v;
        return s;
    }
};

}  // namespace caustic
