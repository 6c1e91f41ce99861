// Simultaneous perturbation stochastic approximation (paper, section 4; Spall 1998).
//
//   g_k,i = mean over j < q of [y(th + c_k D_kj) - y(th - c_k D_kj)] / (2 c_k D_kj,i)   (Eq. 1)
//   th_k+1 = th_k - a_k g_k                                                            (Eq. 2)
//   a_k = a / (A + k + 1)^alpha,  c_k = c / (k + 1)^gamma   (Table 1: alpha 0.602, gamma 0.101)
//
// D_kj,i is Bernoulli +-1 from a counter-based hash of (seed, k, j, i): no generator state,
// so any thread or device can regenerate any perturbation, runs are reproducible bit for bit
// and a run can resume at any k. The step pieces below are CAUSTIC_CPU_GPU so that the CPU
// optimizer and the device-side loop take exactly the same steps.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "caustic/base/config.h"
#include "caustic/optimize/objective.h"
#include "caustic/optimize/optimizer.h"
#include "caustic/scene/sampling.h"

namespace caustic {

// +1 or -1: the i-th component of perturbation j of iteration k.
CAUSTIC_CPU_GPU inline float spsaSign(std::uint32_t seed, int k, int j, int i) {
    const std::uint32_t key =
        hash32(seed * 0x9E3779B9u ^ hash32(static_cast<std::uint32_t>(k) * 0x85EBCA6Bu +
                                           static_cast<std::uint32_t>(j) * 0xC2B2AE35u));
    return (hash32(key + static_cast<std::uint32_t>(i)) & 1u) ? 1.0f : -1.0f;
}

struct SpsaGains {
    double a = 0, c = 0, A = 0;
    double alpha = 0.602, gamma = 0.101;

    CAUSTIC_CPU_GPU double ak(int k) const { return a / pow(A + k + 1, alpha); }
    CAUSTIC_CPU_GPU double ck(int k) const { return c / pow(double(k + 1), gamma); }
};

// One update of component i: th_i -= a_k * mean_j (yPlus_j - yMinus_j) / (2 c_k D_kj,i).
// yPlus/yMinus hold the q evaluations of iteration k. Returns the new value.
CAUSTIC_CPU_GPU inline double spsaUpdate(double theta, const double* yPlus, const double* yMinus,
                                         int q, std::uint32_t seed, int k, int i, double ak,
                                         double ck) {
    double g = 0;
    for (int j = 0; j < q; ++j)
        g += (yPlus[j] - yMinus[j]) * static_cast<double>(spsaSign(seed, k, j, i));
    g /= 2.0 * ck * q;  // 1 / D = D for +-1
    return theta - ak * g;
}

// Heights of perturbation j of iteration k: th + sign * c_k * D_kj (sign = +1 or -1).
CAUSTIC_CPU_GPU inline double spsaProbe(double theta, double sign, std::uint32_t seed, int k, int j,
                                        int i, double ck) {
    return theta + sign * ck * static_cast<double>(spsaSign(seed, k, j, i));
}

struct SpsaSettings {
    int iterations = 2000;
    std::uint32_t seed = 1;
    // Gains; NaN means calibrate (c, a) or derive (A = 10% of the iterations).
    double a = NAN, c = NAN, A = NAN;
    double alpha = 0.602, gamma = 0.101;
    int q = 1;  // gradient estimates averaged per iteration (2q evaluations in one batch)
    // Calibration: the first step should move control points by stepMm on average; c is the
    // smallest probe on a ladder whose objective change stands clear of the noise.
    double stepMm = NAN;            // NaN: 1% of the control-point pitch
    int calibrationDirections = 8;  // directions for |g0| and for the noise estimate
    // Blocking: reject a step whose exact objective exceeds the current one by more than
    // blockingTolerance (relative) and blockingAllowance. Costs one evaluation per iteration
    // (two with resampling, which judges both points under the iteration's pattern). <= 0: off.
    double blockingTolerance = 0.02;
    // Gain check: the calibrated first step, a_0 times the calibration's gradient estimate
    // along each of its directions, must lower the objective along at least half of them; a is
    // halved until it does (at most 30 times; calibrationDirections evaluations a try).
    bool gainCheck = true;
    // Curvature cap: a calibrated a is at most 1.5 (A+1)^alpha / tr H, tr H the mean curvature
    // D^T H D along calibrationDirections Bernoulli directions, measured at the first step's
    // size (2 calibrationDirections evaluations): past 2 / tr H the first steps diverge.
    bool curvatureCap = true;
    // Divergence guard: when the exactly evaluated objective stays above divergenceFactor
    // times the best for divergenceReports reports in a row, the gain a is halved and the run
    // returns to the best point. Not with resampling (the exact objective is then one
    // pattern's, and blocking judges each step under its iteration's pattern).
    bool divergenceGuard = true;
    double divergenceFactor = 1.5;
    int divergenceReports = 3;
    // Every reportEvery iterations the current point is evaluated exactly, in the same batch
    // as its probes, for the record and the best point (with blocking every point is exact).
    int reportEvery = 10;
    // Restarts: while the final MSE stays above restartMse, start again from the initial
    // surface with seed + 1, at most maxRestarts times. restartMse <= 0: off.
    double restartMse = 0;
    int maxRestarts = 2;
    // Resampling: every iteration renders its probes with a fresh sample pattern (the same
    // for all probes of the iteration: common random numbers), so the sampling error averages
    // out instead of being fitted. Exact evaluations (records, best point, the end) use the
    // base pattern, at one extra evaluation per report.
    bool resample = false;
    // Optional box on the heights (mm); lo >= hi: none.
    double heightLoMm = 0, heightHiMm = 0;
    // An absolute allowance (objective units) blocking adds to its relative tolerance: the
    // design run sets twice the calibration's noise, so that noise alone blocks no step.
    double blockingAllowance = 0;

    // The paper's loop as it is: no blocking, no gain check, no divergence guard (what the
    // device loop runs, and what timings of the paper's iteration measure).
    static SpsaSettings paperLoop() {
        SpsaSettings s;
        s.blockingTolerance = 0;
        s.gainCheck = false;
        s.divergenceGuard = false;
        return s;
    }
};

// The calibration's findings, printed and saved with the run.
struct SpsaCalibration {
    double a = 0, c = 0, A = 0;
    double noiseStd = 0;         // std of the objective under probes far below c
    double meanAbsGradient = 0;  // mean |g0,i| at c
    double stepMm = 0;
    std::int64_t evaluations = 0;
    bool calibratedA = false, calibratedC = false;
    double curvature = 0;          // mean D^T H D at the first step's size; 0: not resolved
    bool curvatureCapped = false;  // a was lowered to 1.5 (A+1)^alpha / curvature
    int gainHalvings = 0;          // by the gain check
    bool gainLowers = true;        // the gain check's verdict for the a returned
};

class SpsaOptimizer {
  public:
    explicit SpsaOptimizer(SpsaSettings settings) : settings_(settings) {}

    // pitchMm: control-point spacing, the scale for default c ladder and step.
    SpsaCalibration calibrate(BatchFunction& f, const std::vector<double>& theta0, double pitchMm);
    // Runs from theta0 with the given gains (calibrate first, or fill them in), iterations
    // firstIteration .. firstIteration + settings.iterations - 1: a run continued in new
    // coordinates keeps its gain schedule and its perturbation sequence.
    OptimizerResult run(BatchFunction& f, const std::vector<double>& theta0, const SpsaGains& gains,
                        const OptimizerCallbacks& cb, int firstIteration = 0);

    const SpsaSettings& settings() const { return settings_; }

  private:
    SpsaSettings settings_;
};

}  // namespace caustic
