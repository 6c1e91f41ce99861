// Error fields are drawn serially inside one trial and in parallel across trials; Eigen must
// not start threads of its own inside them (and its products stay deterministic).
#define EIGEN_DONT_PARALLELIZE
// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's AVX-512 kernels (-march=native).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "caustic/scene/error_model.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "caustic/base/config.h"
#include "caustic/base/error.h"
#include "caustic/base/json_view.h"
#include "caustic/scene/surface.h"

namespace caustic {

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

std::uint64_t mix64(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

// The symmetric square root of the correlation matrix exp(-((i-k) h)^2 / l^2), i, k < n.
// Through the eigen-decomposition: the Gaussian kernel's matrix is positive semidefinite but
// numerically singular for l >> h, where a Cholesky factor would fail; tiny negative
// eigenvalues from rounding are clamped to zero.
std::vector<double> correlationSqrt(int n, double pitchMm, double lengthMm) {
    Eigen::MatrixXd c(n, n);
    for (int i = 0; i < n; ++i)
        for (int k = 0; k < n; ++k) {
            const double r = (i - k) * pitchMm / lengthMm;
            c(i, k) = std::exp(-r * r);
        }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(c);
    CAUSTIC_CHECK(es.info() == Eigen::Success);
    const Eigen::VectorXd s = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    const Eigen::MatrixXd root = es.eigenvectors() * s.asDiagonal() * es.eigenvectors().transpose();
    std::vector<double> out(std::size_t(n) * n);
    for (int i = 0; i < n; ++i)
        for (int k = 0; k < n; ++k) out[std::size_t(i) * n + k] = root(i, k);
    return out;
}

// Two independent standard normals (Box-Muller; u1 in (0, 1] keeps the log finite).
void normalPair(SplitMix64& rng, double* a, double* b) {
    const double u1 = (double(rng.next() >> 11) + 1.0) * 0x1.0p-53;
    const double u2 = rng.unit();
    const double r = std::sqrt(-2.0 * std::log(u1));
    *a = r * std::cos(2.0 * kPi * u2);
    *b = r * std::sin(2.0 * kPi * u2);
}

void fillNormal(SplitMix64& rng, double* out, std::size_t n) {
    std::size_t i = 0;
    for (; i + 1 < n; i += 2) normalPair(rng, out + i, out + i + 1);
    if (i < n) {
        double spare;
        normalPair(rng, out + i, &spare);
    }
}

}  // namespace

const char* errorModelName(ErrorModelKind kind) {
    switch (kind) {
        case ErrorModelKind::Gaussian:
            return "gaussian";
        case ErrorModelKind::Correlated:
            return "correlated";
        case ErrorModelKind::Uniform:
        default:
            return "uniform";
    }
}

ToleranceModel readToleranceModel(const nlohmann::json& scene, const std::string& file) {
    ToleranceModel out;
    if (!scene.is_object() || !scene.contains("tolerance")) return out;
    const detail::JsonView t(scene.at("tolerance"), file, "/tolerance");
    t.requireObject();
    if (t.has("precision_mm")) {
        const detail::JsonView v = t.at("precision_mm");
        out.precisionsMm.clear();
        if (v.json().is_array()) {
            if (v.json().empty()) v.fail("expected a non-empty array of precisions in mm");
            if (v.json().size() > std::size_t(kMaxTolerancePrecisions))
                v.fail("expected at most " + std::to_string(kMaxTolerancePrecisions) +
                       " precisions, got " + std::to_string(v.json().size()));
            for (std::size_t i = 0; i < v.json().size(); ++i)
                out.precisionsMm.push_back(v.at(i).number(0, 1e3, "a precision in mm >= 0"));
        } else {
            out.precisionsMm.push_back(
                v.number(0, 1e3, "a precision in mm >= 0 (or an array of them)"));
        }
    }
    if (t.has("model")) {
        const std::string m = t.at("model").oneOf({"uniform", "gaussian", "correlated"});
        out.model.kind = m == "uniform"    ? ErrorModelKind::Uniform
                         : m == "gaussian" ? ErrorModelKind::Gaussian
                                           : ErrorModelKind::Correlated;
    }
    if (t.has("correlation_length_mm"))
        out.model.correlationLengthMm =
            t.at("correlation_length_mm").positive("a correlation length in mm > 0");
    return out;
}

SplitMix64 trialStream(std::uint64_t seed, std::uint64_t trial) {
    return SplitMix64{mix64(mix64(seed + 0x632BE59BD9B4E019ull) ^ (trial * 0xD1B54A32D192ED03ull))};
}

ErrorFieldSampler::ErrorFieldSampler(const SurfaceGrid& grid, const ErrorModel& model,
                                     std::uint64_t seed)
    : grid_(grid), model_(model), seed_(seed) {
    // A facet grid's field lives on its (nx+1) x (ny+1) corners (unitField).
    const int extra = grid_.kind == SurfaceKind::Facets ? 1 : 0;
    if (model_.kind == ErrorModelKind::Correlated) {
        CAUSTIC_CHECK_GT(model_.correlationLengthMm, 0.0);
        sqrtX_ = correlationSqrt(grid_.nx + extra, grid_.hxMm, model_.correlationLengthMm);
        sqrtY_ = correlationSqrt(grid_.ny + extra, grid_.hyMm, model_.correlationLengthMm);
    }
}

void ErrorFieldSampler::unitField(std::uint64_t trial, double* out) const {
    if (grid_.kind != SurfaceKind::Facets) {
        pointField(trial, grid_.nx, grid_.ny, out);
        return;
    }
    // Facets follow the field at their four corners: the least-squares plane through them,
    // centre height the corners' mean, rises the differences of the sides' means.
    const int nx = grid_.nx, ny = grid_.ny, cx = nx + 1;
    std::vector<double> c(std::size_t(cx) * (ny + 1));
    pointField(trial, cx, ny + 1, c.data());
    const std::size_t n = std::size_t(nx) * ny;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const double e00 = c[std::size_t(j) * cx + i], e10 = c[std::size_t(j) * cx + i + 1];
            const double e01 = c[std::size_t(j + 1) * cx + i];
            const double e11 = c[std::size_t(j + 1) * cx + i + 1];
            const std::size_t f = std::size_t(j) * nx + i;
            out[f] = 0.25 * (e00 + e10 + e01 + e11);
            out[n + f] = 0.5 * (e10 + e11 - e00 - e01);
            out[2 * n + f] = 0.5 * (e01 + e11 - e00 - e10);
        }
}

void ErrorFieldSampler::pointField(std::uint64_t trial, int nx, int ny, double* out) const {
    const std::size_t n = std::size_t(nx) * ny;
    SplitMix64 rng = trialStream(seed_, trial);
    switch (model_.kind) {
        case ErrorModelKind::Uniform:
            for (std::size_t i = 0; i < n; ++i) out[i] = 2.0 * rng.unit() - 1.0;
            return;
        case ErrorModelKind::Gaussian:
            fillNormal(rng, out, n);
            return;
        case ErrorModelKind::Correlated: {
            RowMatrix w(ny, nx);
            fillNormal(rng, w.data(), n);
            const Eigen::Map<const RowMatrix> sx(sqrtX_.data(), nx, nx);
            const Eigen::Map<const RowMatrix> sy(sqrtY_.data(), ny, ny);
            // e(j, i) = sum_b,a Sy(j, b) W(b, a) Sx(i, a): covariance Cy(j, l) Cx(i, k).
            const RowMatrix e = sy * w * sx.transpose();
            std::copy(e.data(), e.data() + n, out);
            return;
        }
    }
}

SurfaceError surfaceError(const SurfaceGrid& grid, const double* errorMm) {
    constexpr int kPerAxis = 4;
    double sum2 = 0, maxAbs = 0;
    // A mesh's or a facet grid's error is its own kind of surface, evaluated as such.
    const Surface piecewise =
        grid.kind == SurfaceKind::BSpline
            ? Surface()
            : Surface(grid.kind, grid.shading,
                      Aperture{grid.x0Mm, grid.x1Mm(), grid.y0Mm, grid.y1Mm()}, grid.nx, grid.ny,
                      std::vector<double>(errorMm, errorMm + grid.parameterCount()));
    for (int pj = 0; pj < grid.spansY(); ++pj)
        for (int pi = 0; pi < grid.spansX(); ++pi) {
            const double* c = errorMm + std::size_t(pj) * grid.nx + pi;
            for (int b = 0; b < kPerAxis; ++b)
                for (int a = 0; a < kPerAxis; ++a) {
                    const double u = (a + 0.5) / kPerAxis, v = (b + 0.5) / kPerAxis;
                    const double z = grid.kind == SurfaceKind::BSpline
                                         ? evalSpan<double>(c, grid.nx, u, v).z
                                         : piecewise
                                               .evaluate(grid.x0Mm + (pi + u) * grid.hxMm,
                                                         grid.y0Mm + (pj + v) * grid.hyMm)
                                               .z;
                    sum2 += z * z;
                    maxAbs = std::max(maxAbs, std::fabs(z));
                }
        }
    const double count = double(grid.patchCount()) * kPerAxis * kPerAxis;
    return {std::sqrt(sum2 / count), maxAbs};
}

}  // namespace caustic
