#include "caustic/optimize/annealing.h"

#include <algorithm>
#include <chrono>

#include "caustic/base/config.h"
#include "caustic/base/error.h"
#include "caustic/scene/sampling.h"

namespace caustic {

namespace {

using Clock = std::chrono::steady_clock;

// Standard normal deviate number i of move k (Box-Muller on two hashed uniforms).
double gaussian(std::uint32_t seed, int k, int i) {
    const std::uint32_t key = hash32(seed * 0x27D4EB2Fu ^ hash32(static_cast<std::uint32_t>(k)));
    const std::uint32_t a = hash32(key + 2u * static_cast<std::uint32_t>(i));
    const std::uint32_t b = hash32(key + 2u * static_cast<std::uint32_t>(i) + 1u);
    const double u1 = (double(a) + 1.0) / 4294967297.0;  // (0, 1]
    const double u2 = double(b) / 4294967296.0;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

double uniform(std::uint32_t seed, int k) {
    return double(
               hash32(hash32(seed * 0x165667B1u + 0x9E3779B9u) ^ static_cast<std::uint32_t>(k))) /
           4294967296.0;
}

void propose(const std::vector<double>& theta, double step, std::uint32_t seed, int k,
             const AnnealingSettings& s, std::vector<double>* out) {
    for (std::size_t i = 0; i < theta.size(); ++i) {
        double v = theta[i] + step * gaussian(seed, k, static_cast<int>(i));
        if (s.heightLoMm < s.heightHiMm) v = std::clamp(v, s.heightLoMm, s.heightHiMm);
        (*out)[i] = v;
    }
}

}  // namespace

AnnealingCalibration AnnealingOptimizer::calibrate(BatchFunction& f,
                                                   const std::vector<double>& theta0,
                                                   double pitchMm) {
    const AnnealingSettings& s = settings_;
    AnnealingCalibration cal;
    const std::int64_t e0 = f.evaluations();
    cal.stepMm = std::isnan(s.stepMm) ? 0.01 * pitchMm : s.stepMm;
    if (!std::isnan(s.t0)) {
        cal.t0 = s.t0;
        return cal;
    }
    cal.calibratedT0 = true;
    const double y0 = f.evaluate(theta0);
    const int n = std::max(1, s.calibrationMoves);
    const int p = static_cast<int>(theta0.size());
    std::vector<double> batch(std::size_t(n) * p), y(n), move(p);
    for (int j = 0; j < n; ++j) {
        propose(theta0, cal.stepMm, s.seed ^ 0xCA11B8A7u, j, s, &move);
        std::copy(move.begin(), move.end(), batch.begin() + std::size_t(j) * p);
    }
    f.evaluate(batch.data(), n, y.data());
    double sum = 0;
    int up = 0;
    for (double v : y)
        if (v > y0) {
            sum += v - y0;
            ++up;
        }
    cal.meanUphill = up > 0 ? sum / up : 0;
    cal.t0 = cal.meanUphill > 0 ? -cal.meanUphill / std::log(s.initialAcceptance) : 1e-3 * y0;
    if (!(cal.t0 > 0)) cal.t0 = 1e-30;
    cal.evaluations = f.evaluations() - e0;
    return cal;
}

OptimizerResult AnnealingOptimizer::run(BatchFunction& f, const std::vector<double>& theta0,
                                        const AnnealingCalibration& cal,
                                        const OptimizerCallbacks& cb) {
    const AnnealingSettings& s = settings_;
    const auto t0 = Clock::now();
    const int p = static_cast<int>(theta0.size());
    CAUSTIC_CHECK_EQ(p, f.dimension());
    OptimizerResult res;
    const std::int64_t e0 = f.evaluations();
    std::vector<double> theta = theta0, cand(p);
    double e = f.evaluate(theta);
    res.bestHeights = theta;
    res.bestMse = e;
    const int n = std::max(1, s.iterations);
    const int every = std::max(1, s.reportEvery);
    int acceptedBlock = 0, movesBlock = 0, k = 0;
    double lastRate = 1;
    for (; k < n; ++k) {
        if (cb.cancelled && cb.cancelled()) {
            res.cancelled = true;
            break;
        }
        const double frac = n > 1 ? double(k) / (n - 1) : 0.0;
        const double T = cal.t0 * std::pow(s.finalTemperatureRatio, frac);
        const double step = cal.stepMm * std::sqrt(T / cal.t0);
        if (k % every == 0 && cb.progress) {
            if (movesBlock > 0) lastRate = double(acceptedBlock) / movesBlock;
            acceptedBlock = movesBlock = 0;
            ProgressRecord r{0,
                             k,
                             f.evaluations() - e0,
                             e,
                             res.bestMse,
                             step,
                             0,
                             T,
                             lastRate,
                             std::chrono::duration<double>(Clock::now() - t0).count()};
            cb.progress(r, theta);
        }
        propose(theta, step, s.seed, k, s, &cand);
        const double ec = f.evaluate(cand);
        ++movesBlock;
        const double dE = ec - e;
        if (std::isfinite(ec) && (dE <= 0 || uniform(s.seed, k) < std::exp(-dE / T))) {
            theta.swap(cand);
            e = ec;
            ++acceptedBlock;
            if (e < res.bestMse) {
                res.bestMse = e;
                res.bestHeights = theta;
            }
        }
    }
    res.iterations = k;
    res.finalHeights = theta;
    res.finalMse = e;
    res.evaluations = f.evaluations() - e0;
    res.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    res.stopReason = res.cancelled ? "cancelled" : "iterations";
    if (cb.progress) {
        ProgressRecord r{0,
                         k,
                         res.evaluations,
                         e,
                         res.bestMse,
                         0,
                         0,
                         cal.t0 * s.finalTemperatureRatio,
                         movesBlock > 0 ? double(acceptedBlock) / movesBlock : lastRate,
                         res.seconds};
        cb.progress(r, theta);
    }
    return res;
}

}  // namespace caustic
