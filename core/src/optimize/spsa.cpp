#include "caustic/optimize/spsa.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "caustic/base/error.h"

namespace caustic {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Calibration probes use their own key so they never coincide with an iteration's.
constexpr std::uint32_t kCalibrationKey = 0xCA11B8A7u;

// y(th + h D_j) - y(th - h D_j) for n directions, one batch of 2n evaluations; their mean
// absolute value is returned.
double meanAbsDifference(BatchFunction& f, const std::vector<double>& theta, double h, int n,
                         std::uint32_t seed, int ladder,
                         std::vector<double>* differences = nullptr) {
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
    if (differences) differences->resize(n);
    for (int j = 0; j < n; ++j) {
        s += std::fabs(y[2 * j] - y[2 * j + 1]);
        if (differences) (*differences)[j] = y[2 * j] - y[2 * j + 1];
    }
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
    std::vector<double> diffs;
    int ladderUsed = 0;
    if (std::isnan(c)) {
        // The smallest probe on a ladder whose objective change stands clear of the noise
        // (10 sigma) and of rounding (0.1% of the objective).
        cal.calibratedC = true;
        const double ladder[] = {1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1, 3e-1};
        int idx = 0;
        for (double frac : ladder) {
            c = frac * pitchMm;
            ladderUsed = idx;
            meanDiff = meanAbsDifference(f, theta0, c, n, s.seed, idx++, &diffs);
            if (meanDiff >= 10 * cal.noiseStd && meanDiff >= 1e-3 * y0) break;
        }
    } else {
        meanDiff = meanAbsDifference(f, theta0, c, n, s.seed, 0, &diffs);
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
    if (cal.calibratedA && meanDiff > 0 && s.curvatureCap) {
        // Curvature cap. Along a perturbation D the objective is y0 + t D^T g + t^2 D^T H D / 2,
        // and SPSA's step moves th by -a_k (D^T g) D. For a quadratic, in expectation over
        // Bernoulli D (E[D D^T] = I, D^T H D ~ tr H), the excess f - f* of each Hessian mode
        // of curvature lambda is multiplied by 1 - 2 a lambda + a^2 lambda tr H per step: least
        // at a = 1/tr H, above 1 (divergence) past 2/tr H, whatever the gradient's size. Spall's
        // rule knows only the gradient: where the start's gradient is small for its curvature
        // (a start close to the optimum) it asks for gains that diverge.
        // The cap is 1.5 / tr H, three quarters of the way to divergence: the gains decay from
        // a_0, so a run spends most of its iterations well below it. (Measured on the water
        // reconstruction, docs/design.md: in Gauss-Newton coordinates Spall's rule asked for
        // 0.90 of 2 / tr H and converged fastest; on the plain heights it asked for 1.56 of it
        // and diverged.) D^T H D is read off the symmetric second difference at the first
        // step's own size, [y(th + s D) + y(th - s D) - 2 y0] / s^2, along the calibration's
        // directions; the cap applies only where that difference stands clear of the noise.
        const int p = static_cast<int>(theta0.size());
        const double h = cal.stepMm;
        std::vector<double> batch(std::size_t(2 * n) * p), y(2 * n);
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < p; ++i) {
                const double d = spsaSign(s.seed ^ kCalibrationKey, -2, j, i);
                batch[std::size_t(2 * j) * p + i] = theta0[i] + h * d;
                batch[std::size_t(2 * j + 1) * p + i] = theta0[i] - h * d;
            }
        f.evaluate(batch.data(), 2 * n, y.data());
        double second = 0;
        bool finite = true;
        for (int j = 0; j < n; ++j) {
            finite = finite && std::isfinite(y[2 * j]) && std::isfinite(y[2 * j + 1]);
            second += (y[2 * j] + y[2 * j + 1] - 2 * y0) / n;
        }
        // Clear of the noise: y0's own share (2 sigma) does not average out over directions.
        if (finite && second > 20 * cal.noiseStd) {
            cal.curvature = second / (h * h);
            const double aCap = 1.5 * std::pow(cal.A + 1, s.alpha) / cal.curvature;
            if (cal.a > aCap) {
                cal.a = aCap;
                cal.curvatureCapped = true;
            }
        }
    }
    if (s.gainCheck && cal.calibratedA && meanDiff > 0) {
        // The first step along each calibration direction j: th0 - a_0 g_j with
        // g_j = diff_j / (2c) D_j. Halve a until it lowers the objective along at least half.
        const int p = static_cast<int>(theta0.size());
        const double a0Factor = 1.0 / std::pow(cal.A + 1, s.alpha);
        std::vector<double> batch(std::size_t(n) * p), y(n);
        for (int tries = 0;; ++tries) {
            const double a0 = cal.a * a0Factor;
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < p; ++i) {
                    const double d = spsaSign(s.seed ^ kCalibrationKey, ladderUsed, j, i);
                    batch[std::size_t(j) * p + i] = theta0[i] - a0 * diffs[j] / (2 * c) * d;
                }
            f.evaluate(batch.data(), n, y.data());
            int lower = 0;
            for (int j = 0; j < n; ++j) lower += std::isfinite(y[j]) && y[j] < y0 ? 1 : 0;
            cal.gainLowers = 2 * lower >= n;
            if (cal.gainLowers || tries >= 30) break;
            cal.a *= 0.5;
            ++cal.gainHalvings;
        }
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
    double gainScale = 1;  // halved by the divergence guard
    int above = 0;         // reports in a row far above the best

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
            const double ak = gainScale * gains.ak(k), ck = gains.ck(k);
            const bool report = k % every == 0;
            const bool exactHere = report && !blocking && !s.resample;
            // With resampling, blocking judges a step under the iteration's own pattern (the
            // current point evaluated in the probes' batch): judged on the base pattern, it
            // would fit that pattern's sampling error, which resampling is there to average out.
            const bool judgeOnPattern = blocking && s.resample;
            if (s.resample) {
                if (report) {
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
            const bool withCurrent = exactHere || judgeOnPattern;
            if (withCurrent)
                std::copy(theta.begin(), theta.end(), batch.begin() + std::size_t(2 * q) * p);
            f.evaluate(batch.data(), 2 * q + (withCurrent ? 1 : 0), y.data());
            if (exactHere) {
                yCur = y[2 * q];
                consider(theta, yCur);
            }
            const double yRef = judgeOnPattern ? y[2 * q] : yCur;
            // The guard watches the exact objective; with resampling that is one pattern's
            // estimate, whose minimum is not the run's goal (blocking under each iteration's
            // pattern keeps such a run from diverging instead).
            if (report && s.divergenceGuard && !s.resample && k > firstIteration) {
                // yCur is exact at a report (evaluated in the batch, or by blocking).
                above = yCur > s.divergenceFactor * res.bestMse ? above + 1 : 0;
                if (above >= s.divergenceReports) {
                    gainScale *= 0.5;
                    theta = res.bestHeights;
                    yCur = res.bestMse;
                    above = 0;
                    ++res.divergenceResets;
                    continue;
                }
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
                const double yNext = f.evaluate(next);
                if (std::isfinite(yNext) &&
                    yNext <= yRef * (1 + s.blockingTolerance) + s.blockingAllowance) {
                    theta.swap(next);
                    if (!judgeOnPattern) {  // an exact value: the record's and the best's
                        yCur = yNext;
                        consider(theta, yCur);
                    }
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
                             gainScale * gains.ak(k),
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
