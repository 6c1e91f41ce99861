// Device-side timing of a captured CUDA graph (CudaRenderer::timeDeviceMse and
// CudaSpsa::timeIterations): CUDA events around batches of replays, the median of the batches.
#pragma once

#include <algorithm>
#include <vector>

#include "cuda_check.h"

namespace caustic::cuda {

struct ReplayTiming {
    int warmupReplays = 3;       // replays before any timing (module load, first touch)
    int probeReplays = 3;        // replays of the first estimate that sizes the batches
    double batchSeconds = 5e-3;  // replays per batch: about this long
    int maxBatchReplays = 10000;
};

// Median seconds of one replay of `exec` on `stream`, over at least five batches and at least
// `minSeconds` of replays (at most 1000 batches).
inline double medianReplaySeconds(cudaGraphExec_t exec, cudaStream_t stream, double minSeconds,
                                  const ReplayTiming& t = {}) {
    cudaEvent_t start = nullptr, stop = nullptr;
    CUDA_CHECK(cudaEventCreate(&start));
    CUDA_CHECK(cudaEventCreate(&stop));
    auto timeReplays = [&](int reps) {
        CUDA_CHECK(cudaEventRecord(start, stream));
        for (int r = 0; r < reps; ++r) CUDA_CHECK(cudaGraphLaunch(exec, stream));
        CUDA_CHECK(cudaEventRecord(stop, stream));
        CUDA_CHECK(cudaEventSynchronize(stop));
        float ms = 0;
        CUDA_CHECK(cudaEventElapsedTime(&ms, start, stop));
        return 1e-3 * ms / reps;
    };
    timeReplays(t.warmupReplays);
    const double one = timeReplays(t.probeReplays);
    const int reps = static_cast<int>(
        std::clamp(t.batchSeconds / std::max(one, 1e-7), 1.0, double(t.maxBatchReplays)));
    std::vector<double> samples;
    double total = 0;
    while (samples.size() < 5 || total < minSeconds) {
        samples.push_back(timeReplays(reps));
        total += samples.back() * reps;
        if (samples.size() >= 1000) break;
    }
    std::sort(samples.begin(), samples.end());
    CUDA_CHECK(cudaEventDestroy(start));
    CUDA_CHECK(cudaEventDestroy(stop));
    return samples[samples.size() / 2];
}

}  // namespace caustic::cuda
