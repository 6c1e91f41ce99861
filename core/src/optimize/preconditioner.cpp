#include "caustic/optimize/preconditioner.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "caustic/base/error.h"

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
    CAUSTIC_CHECK_EQ(p, renderer.grid().parameterCount());
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    Eigen::MatrixXd h(p, p);
    renderer.jacobianGram(theta.data(), hMm, h.data());
    const double gramSeconds = std::chrono::duration<double>(Clock::now() - t0).count();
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
        // M^T H M = V diag(2 lambda / (lambda + mu)) V^T / gain^2 (jacobianGram's matrix is
        // J^T J / N, the Hessian twice that).
        double trace = 0;
        for (int k = 0; k < p; ++k) trace += 2 * lambda(k) / (lambda(k) + mu);
        info->curvatureTrace = gain > 0 ? trace / (gain * gain) : trace;
        info->lambdaMin = lambda.minCoeff();
        info->lambdaMax = lmax;
        info->conditionNumber = (lmax + mu) / (lambda.minCoeff() + mu);
        info->renders = 2 * p;
        info->gramSeconds = gramSeconds;
        info->solveSeconds = std::chrono::duration<double>(Clock::now() - t0).count() - gramSeconds;
    }
    return DenseParametrization(p, p, std::move(rowMajor));
}

}  // namespace caustic
