// Simulated annealing (Metropolis et al. 1953, Kirkpatrick et al. 1983): the paper's baseline.
//
// Move: every control height takes a Gaussian step of standard deviation s_k. The move is
// accepted when it lowers the objective, else with probability exp(-dE / T_k) (Metropolis).
// One evaluation per move, so SPSA and annealing compare at equal evaluations.
// Cooling (geometric, Kirkpatrick): T_k = T0 * r^(k/(N-1)), r = finalTemperatureRatio.
// Step: s_k = s0 * sqrt(T_k / T0), so moves shrink with the temperature (the Gaussian
// proposal of "fast" annealing, scaled so that dE/T stays comparable along the schedule).
// T0 calibration (Kirkpatrick): T0 = -mean(dE+) / ln(p0), from moves of size s0 around the
// start that make things worse, so that such moves are first accepted with probability p0.
// Gaussian steps and the acceptance draws come from the counter-based hash of (seed, k, i):
// same seed, same run.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "caustic/optimize/objective.h"
#include "caustic/optimize/optimizer.h"

namespace caustic {

struct AnnealingSettings {
    int iterations = 4000;  // moves = evaluations
    std::uint32_t seed = 1;
    double t0 = NAN;                 // initial temperature (objective units); NaN: calibrate
    double initialAcceptance = 0.8;  // p0 of the calibration
    double finalTemperatureRatio = 1e-4;
    double stepMm = NAN;  // s0; NaN: 1% of the control-point pitch
    int calibrationMoves = 16;
    int reportEvery = 10;
    double heightLoMm = 0, heightHiMm = 0;  // optional box; lo >= hi: none
};

struct AnnealingCalibration {
    double t0 = 0, stepMm = 0;
    double meanUphill = 0;
    std::int64_t evaluations = 0;
    bool calibratedT0 = false;
};

class AnnealingOptimizer {
  public:
    explicit AnnealingOptimizer(AnnealingSettings s) : settings_(s) {}
    AnnealingCalibration calibrate(BatchFunction& f, const std::vector<double>& theta0,
                                   double pitchMm);
    OptimizerResult run(BatchFunction& f, const std::vector<double>& theta0,
                        const AnnealingCalibration& cal, const OptimizerCallbacks& cb);
    const AnnealingSettings& settings() const { return settings_; }

  private:
    AnnealingSettings settings_;
};

}  // namespace caustic
