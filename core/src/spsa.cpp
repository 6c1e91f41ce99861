#include "caustic/spsa.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "caustic/error.h"

namespace caustic {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Calibration probes use their own key so they never coincide with an iteration's.
constexpr std::uint32_t kCalibrationKey = 0xCA11B8A7u;

// Mean |y(th + h D_j) - y(th - h D_j)| over n directions, one batch of 2n evaluations.
double meanAbsDifference(BatchFunction& f, const std::vector<double>& theta, double h, int n,
                         std::uint32_t seed, int ladder) {
    const int p = static_cast<int>(theta.size());
    std::vector<double> batch(std::size_t(2 * n) * p), y(2 * n);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < p; ++i) {
            const double d = spsaSign(seed ^ kCalibrationKey, ladder, j, i);
            batch[std::size_t(2 * j) * p + i] = theta[i] + h * d;
            batch[std::size_t(2 * j + 1) * p + i] = theta[i] - h * d;
        }
    f.evaluate(batch.data(), 2 * n, y.data());
    double s = 0;
    for (int j = 0; j < n; ++j) s += std::fabs(y[2 * j] - y[2 * j + 1]);
    return s / n;
}

void clampBox(std::vector<double>& theta, const SpsaSettings& s) {
    if (!(s.heightLoMm < s.heightHiMm)) return;
    for (double& t : theta) t = std::clamp(t, s.heightLoMm, s.heightHiMm);
}

}  // namespace

SpsaCalibration SpsaOptimizer::calibrate(BatchFunction& f, const std::vector<double>& theta0,
                                         double pitchMm) {
    const SpsaSettings& s = settings_;
    SpsaCalibration cal;
    const std::int64_t evals0 = f.evaluations();
    const int n = std::max(1, s.calibrationDirections);
    cal.A = std::isnan(s.A) ? 0.1 * s.iterations : s.A;
    cal.stepMm = std::isnan(s.stepMm) ? 0.01 * pitchMm : s.stepMm;

    // Noise: the symmetric second difference [y(th+hD) + y(th-hD) - 2 y(th)] / 2 at a probe a
    // million times smaller than the pitch. Its linear part cancels and its curvature part is
    // negligible, so for a smooth objective it is ~0; for the nearest-pixel splat it measures
    // the jumps of single samples hopping between pixels. Independent noise of std sigma gives
    // this difference a std of sigma * sqrt(3/2).
    const double y0 = f.evaluate(theta0);
    {
        const int p = static_cast<int>(theta0.size());
        std::vector<double> batch(std::size_t(2 * n) * p), y(2 * n);
        const double h = 1e-6 * pitchMm;
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < p; ++i) {
                const double d = spsaSign(s.seed ^ kCalibrationKey, -1, j, i);
                batch[std::size_t(2 * j) * p + i] = theta0[i] + h * d;
                batch[std::size_t(2 * j + 1) * p + i] = theta0[i] - h * d;
            }
        f.evaluate(batch.data(), 2 * n, y.data());
        double m2 = 0;
        for (int j = 0; j < n; ++j) {
            const double second = 0.5 * (y[2 * j] + y[2 * j + 1] - 2 * y0);
            m2 += second * second;
        }
        cal.noiseStd = std::sqrt(m2 / n / 1.5);
    }

    double c = s.c;
    double meanDiff = 0;
    if (std::isnan(c)) {
        // The smallest probe on a ladder whose objective change stands clear of the noise
        // (10 sigma) and of rounding (0.1% of the objective).
        cal.calibratedC = true;
        const double ladder[] = {1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1, 3e-1};
        int idx = 0;
        for (double frac : ladder) {
            c = frac * pitchMm;
            meanDiff = meanAbsDifference(f, theta0, c, n, s.seed, idx++);
            if (meanDiff >= 10 * cal.noiseStd && meanDiff >= 1e-3 * y0) break;
        }
    } else {
        meanDiff = meanAbsDifference(f, theta0, c, n, s.seed, 0);
    }
    cal.c = c;
    cal.meanAbsGradient = meanDiff / (2 * c);  // every component of g0 has this magnitude
    if (std::isnan(s.a)) {
        // Spall's rule: a / (A+1)^alpha * |g0,i| = the desired first change of each height.
        cal.calibratedA = true;
        cal.a = cal.meanAbsGradient > 0
                    ? cal.stepMm * std::pow(cal.A + 1, s.alpha) / cal.meanAbsGradient
                    : cal.stepMm;
    } else {
        cal.a = s.a;
    }
    cal.evaluations = f.evaluations() - evals0;
    return cal;
}

OptimizerResult SpsaOptimizer::run(BatchFunction& f, const std::vector<double>& theta0,
                                   const SpsaGains& gains, const OptimizerCallbacks& cb,
                                   int firstIteration) {
    const SpsaSettings& s = settings_;
    CAUSTIC_CHECK_EQ(static_cast<int>(theta0.size()), f.dimension());
    CAUSTIC_CHECK_GE(s.q, 1);
    const auto t0 = Clock::now();
    const int p = static_cast<int>(theta0.size());
    const int q = s.q;
    const int every = std::max(1, s.reportEvery);
    const bool blocking = s.blockingTolerance > 0;

    OptimizerResult res;
    res.bestHeights = theta0;
    res.bestMse = f.evaluate(theta0);
    const std::int64_t evalsBefore = f.evaluations() - 1;

    std::vector<double> batch(std::size_t(2 * q + 1) * p), y(2 * q + 1), next(p);
    std::vector<double> yPlus(q), yMinus(q);
    auto consider = [&](const std::vector<double>& th, double mse) {
        if (mse < res.bestMse) {
            res.bestMse = mse;
            res.bestHeights = th;
        }
    };

    for (int run = 0;; ++run) {
        const std::uint32_t seed = s.seed + static_cast<std::uint32_t>(run);
        std::vector<double> theta = theta0;
        double yCur = res.bestMse;
        if (run > 0) yCur = f.evaluate(theta);
        const int kEnd = firstIteration + s.iterations;
        int accepted = 0, k = firstIteration;
        for (; k < kEnd; ++k) {
            if (cb.cancelled && cb.cancelled()) {
                res.cancelled = true;
                break;
            }
            const double ak = gains.ak(k), ck = gains.ck(k);
            const bool report = k % every == 0;
            const bool exactHere = report && !blocking && !s.resample;
            if (s.resample) {
                if (report && !blocking) {
                    f.setSampleSeed(0);
                    yCur = f.evaluate(theta);
                    consider(theta, yCur);
                }
                f.setSampleSeed(
                    1u + (hash32(seed * 0x2545F491u ^ hash32(static_cast<std::uint32_t>(k))) >> 1));
            }
            for (int j = 0; j < q; ++j)
                for (int i = 0; i < p; ++i) {
                    batch[std::size_t(2 * j) * p + i] =
                        spsaProbe(theta[i], +1.0, seed, k, j, i, ck);
                    batch[std::size_t(2 * j + 1) * p + i] =
                        spsaProbe(theta[i], -1.0, seed, k, j, i, ck);
                }
            if (exactHere)
                std::copy(theta.begin(), theta.end(), batch.begin() + std::size_t(2 * q) * p);
            f.evaluate(batch.data(), 2 * q + (exactHere ? 1 : 0), y.data());
            if (exactHere) {
                yCur = y[2 * q];
                consider(theta, yCur);
            }
            if (report && cb.progress) {
                ProgressRecord r{run,
                                 k,
                                 f.evaluations() - evalsBefore,
                                 yCur,
                                 res.bestMse,
                                 ak,
                                 ck,
                                 0,
                                 k > firstIteration ? double(accepted) / (k - firstIteration) : 1.0,
                                 secondsSince(t0)};
                cb.progress(r, theta);
            }
            for (int j = 0; j < q; ++j) {
                yPlus[j] = y[2 * j];
                yMinus[j] = y[2 * j + 1];
            }
            for (int i = 0; i < p; ++i)
                next[i] = spsaUpdate(theta[i], yPlus.data(), yMinus.data(), q, seed, k, i, ak, ck);
            clampBox(next, s);
            if (blocking) {
                if (s.resample) f.setSampleSeed(0);
                const double yNext = f.evaluate(next);
                if (std::isfinite(yNext) && yNext <= yCur * (1 + s.blockingTolerance)) {
                    theta.swap(next);
                    yCur = yNext;
                    consider(theta, yCur);
                    ++accepted;
                }
            } else {
                theta.swap(next);
                ++accepted;
            }
        }
        res.iterations += k - firstIteration;
        // The run's last point, exactly.
        f.setSampleSeed(0);
        const double yEnd = f.evaluate(theta);
        consider(theta, yEnd);
        res.finalHeights = theta;
        res.finalMse = yEnd;
        if (cb.progress) {
            ProgressRecord r{run,
                             k,
                             f.evaluations() - evalsBefore,
                             yEnd,
                             res.bestMse,
                             gains.ak(k),
                             gains.ck(k),
                             0,
                             k > firstIteration ? double(accepted) / (k - firstIteration) : 1.0,
                             secondsSince(t0)};
            cb.progress(r, theta);
        }
        res.runs = run + 1;
        if (res.cancelled) break;
        if (!(s.restartMse > 0 && res.bestMse > s.restartMse && run < s.maxRestarts)) break;
    }
    res.evaluations = f.evaluations() - evalsBefore;
    res.seconds = secondsSince(t0);
    res.stopReason = res.cancelled ? "cancelled" : "iterations";
    return res;
}

}  // namespace caustic
