#include "caustic/render/renderer.h"

#include <Eigen/Dense>
#include <algorithm>
#include <vector>

#include "caustic/base/error.h"

namespace caustic {

void centralDifferenceProbes(const double* theta, int p, int i0, int n, double hMm,
                             std::vector<double>& heights) {
    heights.resize(std::size_t(2 * n) * p);
    for (int k = 0; k < n; ++k) {
        std::copy(theta, theta + p, heights.begin() + std::size_t(2 * k) * p);
        std::copy(theta, theta + p, heights.begin() + std::size_t(2 * k + 1) * p);
        heights[std::size_t(2 * k) * p + i0 + k] += hMm;
        heights[std::size_t(2 * k + 1) * p + i0 + k] -= hMm;
    }
}

void Renderer::filteredResidual(const double* heights, const GaussianFilter& filter,
                                const double* filteredTarget, double* r) {
    const std::int64_t pixels = scene().receiver.pixelCount();
    CAUSTIC_CHECK_EQ(std::int64_t(filter.width()) * filter.height(), pixels);
    std::vector<double> image(pixels);
    render(heights, 1, image.data());
    filter.apply(image.data(), r);
    for (std::int64_t k = 0; k < filter.outputCount(); ++k) r[k] -= filteredTarget[k];
}

void Renderer::filteredJacobianTransposeVector(const double* heights, const double* w,
                                               const GaussianFilter& filter, double* out) {
    const std::int64_t pixels = scene().receiver.pixelCount();
    CAUSTIC_CHECK_EQ(std::int64_t(filter.width()) * filter.height(), pixels);
    std::vector<double> back(pixels);
    filter.applyTranspose(w, back.data());
    jacobianTransposeVector(heights, back.data(), out);
}

void Renderer::jacobianNormalProduct(const double* heights, const double* v,
                                     const GaussianFilter& filter, double* out) {
    const std::int64_t pixels = scene().receiver.pixelCount();
    CAUSTIC_CHECK_EQ(std::int64_t(filter.width()) * filter.height(), pixels);
    std::vector<double> jv(pixels), fjv(filter.outputCount());
    jacobianVector(heights, v, jv.data());
    filter.apply(jv.data(), fjv.data());
    filter.applyTranspose(fjv.data(), jv.data());
    jacobianTransposeVector(heights, jv.data(), out);
}

void Renderer::jacobianGram(const double* theta, double hMm, double* jtj) {
    const int p = grid().parameterCount();
    const std::int64_t pixels = scene().receiver.pixelCount();
    // A few control points per batch (memory: 2 * chunk images of 8 bytes a pixel, 64 MiB).
    const int chunk = std::max(
        1, std::min(p, static_cast<int>(std::max<std::int64_t>(1, (64 << 20) / (16 * pixels)))));
    Eigen::MatrixXd j(pixels, p);
    std::vector<double> heights, images;
    for (int i0 = 0; i0 < p; i0 += chunk) {
        const int n = std::min(chunk, p - i0);
        centralDifferenceProbes(theta, p, i0, n, hMm, heights);
        images.resize(std::size_t(2 * n) * pixels);
        render(heights.data(), 2 * n, images.data());
        for (int k = 0; k < n; ++k)
            for (std::int64_t px = 0; px < pixels; ++px)
                j(px, i0 + k) = (images[std::size_t(2 * k) * pixels + px] -
                                 images[std::size_t(2 * k + 1) * pixels + px]) /
                                (2 * hMm);
    }
    Eigen::Map<Eigen::MatrixXd>(jtj, p, p).noalias() =
        (j.transpose() * j) / static_cast<double>(pixels);
}

}  // namespace caustic
