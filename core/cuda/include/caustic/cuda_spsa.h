// SPSA on the GPU with no host round trip per iteration (spsa.h, paper section 4).
//
// One iteration is two kernels of the CUDA renderer: the trace kernel reads its 2q candidates
// as probes of theta generated where they are used (spsaProbe), and the finish kernel, after
// scoring them, applies spsaUpdate (and the box) to theta in the batch's last block. The
// iterations of one reporting period (reportEvery; the first also scores theta itself, as the
// CPU loop does) form one CUDA graph. The host launches graphs back to back and reads progress,
// the report iteration's exact objective and heights, one graph behind.
//
// The steps are SpsaOptimizer::run's: the gains a_k, c_k computed on the host by SpsaGains, the
// same probes, updates, box, restarts and evaluation count. On the same renderer the trajectory
// is the host loop's bit for bit (CudaRenderer's images do not depend on the batch).
#pragma once

#include <memory>
#include <vector>

#include "caustic/cuda_renderer.h"
#include "caustic/optimize/optimizer.h"
#include "caustic/optimize/spsa.h"

namespace caustic {

class CudaSpsa {
  public:
    // Blocking (blockingTolerance > 0), the divergence guard, resampling and q > 64 stay with
    // SpsaOptimizer (SpsaSettings::paperLoop() is what the device loop runs).
    static bool supports(const SpsaSettings& s);

    // target: pixelCount values in W/mm^2 (the objective's target).
    CudaSpsa(CudaRenderer& renderer, const std::vector<double>& targetWPerMm2,
             const SpsaSettings& settings);
    ~CudaSpsa();
    CudaSpsa(const CudaSpsa&) = delete;
    CudaSpsa& operator=(const CudaSpsa&) = delete;

    // As SpsaOptimizer::run (iterations firstIteration .. firstIteration + iterations - 1).
    // Cancellation is polled before each graph, so up to two reporting periods may still run
    // after it; progress records carry the time they were read.
    OptimizerResult run(const std::vector<double>& theta0, const SpsaGains& gains,
                        const OptimizerCallbacks& cb, int firstIteration = 0);

    // Device seconds per iteration (2q evaluations and the update, no reporting): one graph of
    // `iterations` iterations from theta0, replayed, timed with CUDA events (median).
    double timeIterations(const std::vector<double>& theta0, const SpsaGains& gains, int iterations,
                          double minSeconds);

  private:
    struct State;
    std::unique_ptr<State> st_;
};

}  // namespace caustic
