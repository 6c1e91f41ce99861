#include "caustic/preconditioner.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "caustic/error.h"

namespace caustic {

DenseParametrization::DenseParametrization(int rows, int cols, std::vector<double> rowMajor)
    : rows_(rows), cols_(cols), m_(std::move(rowMajor)) {
    CAUSTIC_CHECK_EQ(m_.size(), std::size_t(rows) * cols);
}

void DenseParametrization::apply(const double* theta0, const double* u, double* theta) const {
    // Eigen's vectorised product: the plain loop's serial sum took 9 us for 144 x 144 on the
    // 2-core build machine, more than a CUDA evaluation.
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    const Eigen::Map<const RowMajor> m(m_.data(), rows_, cols_);
    Eigen::Map<Eigen::VectorXd>(theta, rows_).noalias() =
        Eigen::Map<const Eigen::VectorXd>(theta0, rows_) +
        m * Eigen::Map<const Eigen::VectorXd>(u, cols_);
}

DenseParametrization gaussNewtonPreconditioner(Renderer& renderer, const std::vector<double>& theta,
                                               double hMm, double regularization,
                                               GaussNewtonInfo* info) {
    const int p = static_cast<int>(theta.size());
    const std::int64_t pixels = renderer.scene().receiver.pixelCount();
    CAUSTIC_CHECK_EQ(p, renderer.grid().nx * renderer.grid().ny);
    // Central differences, a few control points per batch (memory: 2 * chunk images).
    const int chunk = std::max(
        1, std::min(p, static_cast<int>(std::max<std::int64_t>(1, (64 << 20) / (16 * pixels)))));
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    double renderSeconds = 0;
    Eigen::MatrixXd j(pixels, p);
    std::vector<double> heights, images;
    for (int i0 = 0; i0 < p; i0 += chunk) {
        const int n = std::min(chunk, p - i0);
        heights.assign(std::size_t(2 * n) * p, 0.0);
        images.resize(std::size_t(2 * n) * pixels);
        for (int k = 0; k < n; ++k) {
            std::copy(theta.begin(), theta.end(), heights.begin() + std::size_t(2 * k) * p);
            std::copy(theta.begin(), theta.end(), heights.begin() + std::size_t(2 * k + 1) * p);
            heights[std::size_t(2 * k) * p + i0 + k] += hMm;
            heights[std::size_t(2 * k + 1) * p + i0 + k] -= hMm;
        }
        const auto r0 = Clock::now();
        renderer.render(heights.data(), 2 * n, images.data());
        renderSeconds += std::chrono::duration<double>(Clock::now() - r0).count();
        for (int k = 0; k < n; ++k)
            for (std::int64_t px = 0; px < pixels; ++px)
                j(px, i0 + k) = (images[std::size_t(2 * k) * pixels + px] -
                                 images[std::size_t(2 * k + 1) * pixels + px]) /
                                (2 * hMm);
    }
    const Eigen::MatrixXd h = (j.transpose() * j) / static_cast<double>(pixels);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(h);
    const Eigen::VectorXd lambda = es.eigenvalues().cwiseMax(0.0);
    const double lmax = lambda.maxCoeff();
    const double mu = std::max(regularization * lmax, 1e-300);
    const Eigen::VectorXd inv = (lambda.array() + mu).rsqrt();
    const Eigen::MatrixXd m = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
    std::vector<double> rowMajor(std::size_t(p) * p);
    for (int r = 0; r < p; ++r)
        for (int c = 0; c < p; ++c) rowMajor[std::size_t(r) * p + c] = m(r, c);
    // Scale so that a unit step in u moves a typical height by 1 mm.
    const double gain = DenseParametrization(p, p, rowMajor).typicalGain();
    if (gain > 0)
        for (double& v : rowMajor) v /= gain;
    if (info) {
        info->lambdaMin = lambda.minCoeff();
        info->lambdaMax = lmax;
        info->conditionNumber = (lmax + mu) / (lambda.minCoeff() + mu);
        info->renders = 2 * p;
        info->renderSeconds = renderSeconds;
        info->algebraSeconds =
            std::chrono::duration<double>(Clock::now() - t0).count() - renderSeconds;
    }
    return DenseParametrization(p, p, std::move(rowMajor));
}

}  // namespace caustic
