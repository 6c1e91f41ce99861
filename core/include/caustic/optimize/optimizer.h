// What every optimizer reports while it runs and when it ends.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace caustic {

// One row of a run's convergence record.
struct ProgressRecord {
    int run = 0;                   // restart index (0 for the first run)
    int iteration = 0;             // iterations done in this run
    std::int64_t evaluations = 0;  // objective evaluations so far, all runs, calibration included
    double mse = 0;                // the current point's exact objective
    double bestMse = 0;            // best exactly evaluated objective so far
    double ak = 0, ck = 0;         // SPSA gains (mm per unit gradient, mm); annealing: step, 0
    double temperature = 0;        // annealing only
    double acceptance = 0;  // annealing: acceptance rate of the last block; SPSA: accepted share
    double seconds = 0;     // wall time since the optimizer started
    // The optimizer's own objective where it differs from mse (a gradient method's stage
    // compares blurred images, design_gradient.cpp); NaN: mse itself.
    double objective = NAN;
};

struct OptimizerCallbacks {
    // Called every reportEvery iterations (each optimizer's setting) and at the end of each
    // run, with the current heights (mm) and their exact objective in the record.
    std::function<void(const ProgressRecord&, const std::vector<double>& heights)> progress;
    // Polled once per iteration: true stops the run cleanly (the best point is kept).
    std::function<bool()> cancelled;
};

struct OptimizerResult {
    std::vector<double> bestHeights;  // the best exactly evaluated point
    double bestMse = 0;
    std::vector<double> finalHeights;  // the last iterate of the last run
    double finalMse = 0;               // its exact objective
    std::int64_t evaluations = 0;
    int iterations = 0;  // all runs together
    int runs = 1;        // 1 + restarts made
    bool cancelled = false;
    double seconds = 0;
    std::string stopReason;    // "iterations", "converged", "time budget", "cancelled"
    int divergenceResets = 0;  // SPSA: times the run was sent back to its best point
};

}  // namespace caustic
